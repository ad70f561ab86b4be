// FNV-1a, 64 bit (no cryptographic need): one definition, `include!`d by build.rs (the source
// hash of `DYNLIFT_SOURCE_HASH`) and by percentile/study.rs (a study task's cache key).

/// FNV-1a's 64-bit offset basis: the hash of nothing.
const FNV1A_OFFSET: u64 = 0xcbf2_9ce4_8422_2325;

/// FNV-1a's 64-bit prime.
const FNV1A_PRIME: u64 = 0x0000_0100_0000_01b3;

/// The hash `h` after eating `bytes`.
fn fnv1a_eat(mut h: u64, bytes: &[u8]) -> u64 {
    for b in bytes {
        h ^= u64::from(*b);
        h = h.wrapping_mul(FNV1A_PRIME);
    }
    h
}
