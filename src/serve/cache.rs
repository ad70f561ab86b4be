//! A small bounded in-memory cache of answers, keyed by endpoint and request JSON (first in,
//! first out when full): at most so many answers and so many bytes (keys and answers).

use std::collections::{HashMap, VecDeque};
use std::sync::Mutex;

/// What an answer weighs in the cache, bytes.
pub(crate) trait Weigh {
    /// Bytes held by the answer.
    fn bytes(&self) -> usize;
}

/// Answers by key, at most `capacity` of them and `max_bytes` in all.
pub(crate) struct Cache<V> {
    capacity: usize,
    max_bytes: usize,
    inner: Mutex<Inner<V>>,
}

struct Inner<V> {
    map: HashMap<String, V>,
    order: VecDeque<String>,
    bytes: usize,
}

impl<V: Clone + Weigh> Cache<V> {
    /// An empty cache of at most `capacity` answers and `max_bytes` (0: nothing is kept).
    pub(crate) fn new(capacity: usize, max_bytes: usize) -> Cache<V> {
        Cache {
            capacity,
            max_bytes,
            inner: Mutex::new(Inner {
                map: HashMap::new(),
                order: VecDeque::new(),
                bytes: 0,
            }),
        }
    }

    /// The answer kept for `key`.
    pub(crate) fn get(&self, key: &str) -> Option<V> {
        let inner = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        inner.map.get(key).cloned()
    }

    /// Keep `value` for `key`, dropping the oldest answers while full (an answer larger than
    /// the whole budget is not kept).
    pub(crate) fn insert(&self, key: String, value: V) {
        let weight = key.len() + value.bytes();
        if self.capacity == 0 || weight > self.max_bytes {
            return;
        }
        let mut inner = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        if inner.map.contains_key(&key) {
            return;
        }
        while inner.order.len() >= self.capacity || inner.bytes + weight > self.max_bytes {
            let Some(old) = inner.order.pop_front() else {
                break;
            };
            if let Some(v) = inner.map.remove(&old) {
                inner.bytes -= old.len() + v.bytes();
            }
        }
        inner.bytes += weight;
        inner.order.push_back(key.clone());
        inner.map.insert(key, value);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    impl Weigh for &'static str {
        fn bytes(&self) -> usize {
            self.len()
        }
    }

    #[test]
    fn keeps_at_most_capacity_and_drops_the_oldest() {
        let c = Cache::new(2, 1000);
        c.insert("a".into(), "1");
        c.insert("b".into(), "2");
        c.insert("c".into(), "3");
        assert_eq!(c.get("a"), None);
        assert_eq!(c.get("b"), Some("2"));
        assert_eq!(c.get("c"), Some("3"));
        let none = Cache::new(0, 1000);
        none.insert("a".into(), "1");
        assert_eq!(none.get("a"), None);
    }

    #[test]
    fn keeps_at_most_max_bytes() {
        // Each entry weighs its key and its answer: 1 + 4 bytes.
        let c = Cache::new(100, 12);
        c.insert("a".into(), "1111");
        c.insert("b".into(), "2222");
        c.insert("c".into(), "3333");
        assert_eq!(c.get("a"), None, "10 + 5 > 12: the oldest goes");
        assert_eq!(c.get("b"), Some("2222"));
        assert_eq!(c.get("c"), Some("3333"));
        // Larger than the whole budget: not kept, nothing dropped.
        c.insert("d".into(), "0123456789abc");
        assert_eq!(c.get("d"), None);
        assert_eq!(c.get("b"), Some("2222"));
    }
}
