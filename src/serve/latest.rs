//! Only the latest position of a drag is computed: each page sends a client id
//! (`x-dynlift-client`) and a sequence number (`x-dynlift-seq`) that grows with every change of
//! its inputs. A request whose number is below the newest one seen from the same page is
//! superseded: it is refused (409) before its search starts, so an abandoned drag position
//! never takes a solve slot, and a search already running for it is cancelled (its
//! [`Cancel`] is set: the search stops within one solver iteration and frees its slot).
//! Requests without the headers are never superseded.

use crate::percentile::Cancel;
use axum::http::HeaderMap;
use std::collections::HashMap;
use std::sync::Mutex;

/// Pages remembered; when more arrive, the table is emptied (a forgotten page is only never
/// superseded until its next request).
const MAX_CLIENTS: usize = 4096;

/// A request's place in its page's sequence.
#[derive(Clone, Debug, PartialEq, Eq)]
pub(crate) struct Ticket {
    client: String,
    seq: u64,
}

/// The newest sequence number seen from each page.
#[derive(Default)]
pub(crate) struct Latest {
    newest: Mutex<HashMap<String, u64>>,
    /// The searches running for each page: their sequence number and cancel handle.
    running: Mutex<HashMap<String, Vec<(u64, Cancel)>>>,
}

/// The ticket in a request's headers (`None` without both, or if malformed: a client id is
/// 1–64 ASCII letters, digits, `-` or `_`; a sequence number fits in u64).
pub(crate) fn ticket(headers: &HeaderMap) -> Option<Ticket> {
    let client = headers.get("x-dynlift-client")?.to_str().ok()?;
    let seq = headers.get("x-dynlift-seq")?.to_str().ok()?.parse().ok()?;
    let ok = (1..=64).contains(&client.len())
        && client
            .bytes()
            .all(|b| b.is_ascii_alphanumeric() || b == b'-' || b == b'_');
    ok.then(|| Ticket {
        client: client.to_string(),
        seq,
    })
}

impl Latest {
    /// Record `t`; returns whether it is (still) the newest of its page.
    pub(crate) fn arrive(&self, t: &Ticket) -> bool {
        let mut m = self.newest.lock().unwrap_or_else(|e| e.into_inner());
        if m.len() >= MAX_CLIENTS && !m.contains_key(&t.client) {
            m.clear();
        }
        let newest = m.entry(t.client.clone()).or_insert(t.seq);
        if t.seq > *newest {
            *newest = t.seq;
        }
        let current = t.seq >= *newest;
        let newest = *newest;
        drop(m);
        self.cancel_older(&t.client, newest);
        current
    }

    /// Cancel every running search of `client` numbered below `newest`.
    fn cancel_older(&self, client: &str, newest: u64) {
        let r = self.running.lock().unwrap_or_else(|e| e.into_inner());
        for (seq, cancel) in r.get(client).into_iter().flatten() {
            if *seq < newest {
                cancel.cancel();
            }
        }
    }

    /// Record that `t`'s search is running with `cancel` (cancelled at once if `t` has
    /// already been superseded). Pair with [`Latest::finished`].
    pub(crate) fn started(&self, t: &Ticket, cancel: &Cancel) {
        let mut r = self.running.lock().unwrap_or_else(|e| e.into_inner());
        r.entry(t.client.clone())
            .or_default()
            .push((t.seq, cancel.clone()));
        drop(r);
        if !self.is_current(t) {
            cancel.cancel();
        }
    }

    /// Forget `t`'s running search (the one [`Latest::started`] recorded with `cancel`; each
    /// request has its own handle). An entry lives only while its search runs, so the table
    /// holds at most as many pages as there are solve slots.
    pub(crate) fn finished(&self, t: &Ticket, cancel: &Cancel) {
        let mut r = self.running.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(v) = r.get_mut(&t.client) {
            v.retain(|(_, c)| !c.same_as(cancel));
            if v.is_empty() {
                r.remove(&t.client);
            }
        }
    }

    /// Whether `t` is still the newest of its page (checked again before a search starts).
    pub(crate) fn is_current(&self, t: &Ticket) -> bool {
        let m = self.newest.lock().unwrap_or_else(|e| e.into_inner());
        m.get(&t.client).is_none_or(|&n| t.seq >= n)
    }

    /// The newest number seen from `t`'s page.
    pub(crate) fn newest(&self, t: &Ticket) -> u64 {
        let m = self.newest.lock().unwrap_or_else(|e| e.into_inner());
        m.get(&t.client).copied().unwrap_or(t.seq)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(c: &str, seq: u64) -> Ticket {
        Ticket {
            client: c.into(),
            seq,
        }
    }

    #[test]
    fn a_newer_request_cancels_the_running_search_of_an_older_one() {
        let l = Latest::default();
        let (old, other) = (Cancel::new(), Cancel::new());
        assert!(l.arrive(&t("a", 1)));
        l.started(&t("a", 1), &old);
        assert!(l.arrive(&t("b", 7)));
        l.started(&t("b", 7), &other);
        assert!(!old.is_cancelled());
        assert!(l.arrive(&t("a", 2)));
        assert!(old.is_cancelled(), "page a's older search is cancelled");
        assert!(!other.is_cancelled(), "page b's search is untouched");
        l.finished(&t("a", 1), &old);
        l.finished(&t("b", 7), &other);
        assert!(l.running.lock().unwrap().is_empty());
        // A search that starts after it was superseded is cancelled at once.
        let late = Cancel::new();
        l.started(&t("a", 1), &late);
        assert!(late.is_cancelled());
    }

    #[test]
    fn an_older_request_of_the_same_page_is_superseded() {
        let l = Latest::default();
        assert!(l.arrive(&t("a", 1)));
        assert!(l.arrive(&t("a", 3)));
        assert!(!l.arrive(&t("a", 2)));
        assert!(!l.is_current(&t("a", 1)));
        assert!(l.is_current(&t("a", 3)));
        // Same number: the page's several requests for one set of inputs.
        assert!(l.arrive(&t("a", 3)));
        // Another page is independent.
        assert!(l.arrive(&t("b", 1)));
        assert_eq!(l.newest(&t("a", 0)), 3);
    }

    #[test]
    fn headers_are_checked() {
        let mut h = HeaderMap::new();
        assert_eq!(ticket(&h), None);
        h.insert("x-dynlift-client", "page-1".parse().unwrap());
        h.insert("x-dynlift-seq", "7".parse().unwrap());
        assert_eq!(ticket(&h), Some(t("page-1", 7)));
        h.insert("x-dynlift-client", "a b".parse().unwrap());
        assert_eq!(ticket(&h), None);
        h.insert("x-dynlift-client", "ok".parse().unwrap());
        h.insert("x-dynlift-seq", "-1".parse().unwrap());
        assert_eq!(ticket(&h), None);
    }
}
