//! A small bounded in-memory cache of answers, keyed by endpoint and request JSON (first in,
//! first out when full).

use std::collections::{HashMap, VecDeque};
use std::sync::Mutex;

/// Answers by key, at most `capacity` of them.
pub(crate) struct Cache<V> {
    capacity: usize,
    inner: Mutex<Inner<V>>,
}

struct Inner<V> {
    map: HashMap<String, V>,
    order: VecDeque<String>,
}

impl<V: Clone> Cache<V> {
    /// An empty cache of at most `capacity` answers (0: nothing is kept).
    pub(crate) fn new(capacity: usize) -> Cache<V> {
        Cache {
            capacity,
            inner: Mutex::new(Inner {
                map: HashMap::new(),
                order: VecDeque::new(),
            }),
        }
    }

    /// The answer kept for `key`.
    pub(crate) fn get(&self, key: &str) -> Option<V> {
        let inner = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        inner.map.get(key).cloned()
    }

    /// Keep `value` for `key`, dropping the oldest answer when full.
    pub(crate) fn insert(&self, key: String, value: V) {
        if self.capacity == 0 {
            return;
        }
        let mut inner = self.inner.lock().unwrap_or_else(|e| e.into_inner());
        if inner.map.contains_key(&key) {
            return;
        }
        while inner.order.len() >= self.capacity {
            if let Some(old) = inner.order.pop_front() {
                inner.map.remove(&old);
            }
        }
        inner.order.push_back(key.clone());
        inner.map.insert(key, value);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use axum::body::Bytes;

    #[test]
    fn keeps_at_most_capacity_and_drops_the_oldest() {
        let c = Cache::new(2);
        c.insert("a".into(), Bytes::from_static(b"1"));
        c.insert("b".into(), Bytes::from_static(b"2"));
        c.insert("c".into(), Bytes::from_static(b"3"));
        assert_eq!(c.get("a"), None);
        assert_eq!(c.get("b").as_deref(), Some(&b"2"[..]));
        assert_eq!(c.get("c").as_deref(), Some(&b"3"[..]));
        let none = Cache::new(0);
        none.insert("a".into(), Bytes::from_static(b"1"));
        assert_eq!(none.get("a"), None);
    }
}
