//! `dynlift serve`: a local web app over the library API ([`crate::api`]).
//!
//! Every endpoint under `/api/` takes an `api::…Request` as a JSON body, calls the `api::…`
//! function and answers with its response serialised exactly as the CLI's `--json` prints it
//! (docs/API.md). The page at `/` is embedded in the binary and uses only this API.
//!
//! Safety: request bodies are size-limited and parsed in memory; no file-system path comes
//! from a request (a task's strength database must be a built-in one); each solve's wall time
//! is capped; at most [`ServeConfig::max_concurrent_solves`] searches run at once, at most
//! [`ServeConfig::max_queued_solves`] more wait (first come, first served, for at most
//! [`ServeConfig::queue_wait_s`]) and a request beyond that gets 503 rather than a queue without
//! end; a request superseded by a newer one from
//! the same page (see [`latest`]) is refused (409) before its search starts; every answer
//! carries a Content-Security-Policy and `X-Content-Type-Options: nosniff`.

mod cache;
pub mod downloads;
mod endpoints;
pub mod latest;
pub mod motion;
pub mod upload;

use crate::percentile::Cancel;
use axum::body::{Body, Bytes};
use axum::extract::rejection::BytesRejection;
use axum::extract::{DefaultBodyLimit, Request, State};
use axum::http::{header, HeaderMap, HeaderValue, Method, StatusCode, Uri};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use axum::Router;
use std::collections::HashMap;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{watch, Semaphore};

pub use crate::api::ReportRequest;
pub use downloads::TaskFileRequest;
pub use endpoints::{Endpoint, Reply, Searches};
pub use motion::MotionRequest;

/// Limits of the web app.
#[derive(Clone, Debug)]
pub struct ServeConfig {
    /// Searches (percentile, capable, predict) running at once; more get 503 (0: every such
    /// search gets 503).
    pub max_concurrent_solves: usize,
    /// Long searches (max-weight, the HTML report, a trial's analysis: each many solves)
    /// running at once, beside the others, so that they never take the slots of the quick
    /// questions a drag asks; more get 503 (0: every long search gets 503).
    pub max_concurrent_long_searches: usize,
    /// Requests of each kind (searches, long searches) that may wait, first come first
    /// served, for a slot when every slot is taken; one more gets 503 at once (0: no waiting).
    /// A bounded queue: a drag's request gets the next free slot instead of retrying blind.
    pub max_queued_solves: usize,
    /// The longest a request waits for a slot before it is answered 503, s.
    pub queue_wait_s: f64,
    /// Largest request body, bytes; a larger one gets 413.
    pub max_body_bytes: usize,
    /// Largest uploaded motion-capture trial (`/api/analyze`), bytes; a larger one gets 413.
    pub max_upload_bytes: usize,
    /// Cap on a task's `optimisation.max_time_s` (the wall time of one solve), s.
    pub max_solve_time_s: f64,
    /// Wall time after which a request is answered 503 (its search goes on, holding its slot,
    /// until the per-solve caps end it), s.
    pub request_deadline_s: f64,
    /// Answers kept in the in-memory cache (keyed by endpoint and request).
    pub cache_entries: usize,
    /// Bytes the cache may hold in all (keys and answers: a motion is ~140 KB, a report
    /// ~360 KB); the oldest answers go first.
    pub cache_bytes: usize,
    /// The longest a request's body may take to arrive in full, s; a slower one (a client
    /// that sends its headers, then dribbles or withholds its body) gets 408 and its
    /// connection is closed, instead of holding it for good.
    pub body_timeout_s: f64,
    /// The longest a connection may take to send a request's headers, or stay idle between
    /// requests, s (used by [`serve`]); then it is closed.
    pub header_timeout_s: f64,
    /// Connections open at once (used by [`serve`]); a further one waits in the listen
    /// backlog until one closes, so that a flood of idle connections cannot use up the
    /// process's file descriptors.
    pub max_connections: usize,
    /// Whether the server listens on a loopback address only (the default, 127.0.0.1): then
    /// a request whose `Host` is not a loopback name (`localhost`, `127.0.0.1`, `[::1]`, any
    /// port) is refused with 403, so that a web page whose domain is made to resolve to
    /// 127.0.0.1 (DNS rebinding) cannot use the app and read its answers as its own origin.
    pub loopback_only: bool,
}

impl Default for ServeConfig {
    fn default() -> Self {
        ServeConfig {
            max_concurrent_solves: 2,
            max_concurrent_long_searches: 1,
            max_queued_solves: 8,
            queue_wait_s: 10.0,
            max_body_bytes: 256 * 1024,
            max_upload_bytes: 32 * 1024 * 1024,
            max_solve_time_s: 5.0,
            request_deadline_s: 120.0,
            cache_entries: 256,
            cache_bytes: 64 * 1024 * 1024,
            body_timeout_s: 60.0,
            header_timeout_s: 30.0,
            max_connections: 512,
            loopback_only: true,
        }
    }
}

/// State shared by the handlers.
struct AppState {
    config: ServeConfig,
    solves: Arc<Semaphore>,
    long_solves: Arc<Semaphore>,
    cache: cache::Cache<Cached>,
    latest: latest::Latest,
    /// Requests waiting for a slot: searches, long searches.
    queued: [std::sync::atomic::AtomicUsize; 2],
    /// The computations running, by cache key: a request identical to one of them waits for
    /// its answer instead of computing it again.
    inflight: std::sync::Mutex<HashMap<String, watch::Receiver<Option<Cached>>>>,
    /// Finished percentile searches without each joint's own z, for the per-joint request
    /// that follows the page's headline (see [`endpoints::Searches`]).
    searches: endpoints::Searches,
}

/// What a request that missed the cache does: wait for the identical request already being
/// computed, take the answer cached meanwhile, or compute it (and be waited for).
enum Share {
    Join(watch::Receiver<Option<Cached>>),
    Hit(Cached),
    Lead(Leader),
}

/// The request computing an answer others may wait for: it publishes the answer, and on drop
/// (answered, failed or cancelled) leaves the table, so that waiters whose leader failed
/// compute the answer themselves.
struct Leader {
    state: Arc<AppState>,
    key: String,
    tx: watch::Sender<Option<Cached>>,
}

impl Drop for Leader {
    fn drop(&mut self) {
        let mut m = self
            .state
            .inflight
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        m.remove(&self.key);
    }
}

impl AppState {
    /// Join the computation of `key` already running, or take the answer cached since the
    /// caller's own look-up, or lead its computation (under one lock: two identical requests
    /// never both compute).
    fn share(self: &Arc<Self>, key: &str) -> Share {
        let mut m = self.inflight.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(rx) = m.get(key) {
            return Share::Join(rx.clone());
        }
        if let Some(hit) = self.cache.get(key) {
            return Share::Hit(hit);
        }
        let (tx, rx) = watch::channel(None);
        m.insert(key.to_string(), rx);
        Share::Lead(Leader {
            state: self.clone(),
            key: key.to_string(),
            tx,
        })
    }
}

/// The answer of the identical request `rx` waits for, or `None` if that one failed, was
/// cancelled or took longer than `deadline`.
async fn joined(mut rx: watch::Receiver<Option<Cached>>, deadline: Duration) -> Option<Cached> {
    let wait = async {
        loop {
            if let Some(c) = rx.borrow_and_update().clone() {
                return Some(c);
            }
            if rx.changed().await.is_err() {
                return rx.borrow().clone();
            }
        }
    };
    tokio::time::timeout(deadline, wait).await.ok().flatten()
}

/// An answer kept in the cache: its body, type and (for downloads) file name.
#[derive(Clone)]
struct Cached {
    body: Bytes,
    content_type: &'static str,
    filename: Option<String>,
}

impl cache::Weigh for Cached {
    fn bytes(&self) -> usize {
        self.body.len() + self.filename.as_ref().map_or(0, String::len)
    }
}

/// The page's files, embedded at build time.
const INDEX_HTML: &str = include_str!("assets/index.html");
const APP_JS: &str = include_str!("assets/app.js");
const APP_CSS: &str = include_str!("assets/app.css");

/// Finished searches kept for the per-joint request that follows a headline: a page's
/// headline and its other populations', with room for a few pages.
const SEARCHES_KEPT: usize = 64;

/// Content-Security-Policy of every answer: the page's own scripts, styles and API only.
pub const CONTENT_SECURITY_POLICY: &str = "default-src 'self'; script-src 'self'; \
     style-src 'self'; img-src 'self' data:; connect-src 'self'; object-src 'none'; \
     base-uri 'none'; form-action 'none'; frame-ancestors 'none'";

/// The web app: the page and the JSON API.
pub fn router(config: ServeConfig) -> Router {
    let state = Arc::new(AppState {
        solves: Arc::new(Semaphore::new(config.max_concurrent_solves)),
        long_solves: Arc::new(Semaphore::new(config.max_concurrent_long_searches)),
        cache: cache::Cache::new(config.cache_entries, config.cache_bytes),
        latest: latest::Latest::default(),
        queued: Default::default(),
        inflight: Default::default(),
        searches: endpoints::Searches::new(SEARCHES_KEPT, config.cache_bytes),
        config,
    });
    let limit = state.config.max_body_bytes;
    let upload_limit = state.config.max_upload_bytes;
    Router::new()
        .route(
            "/",
            get(|| async { asset("text/html; charset=utf-8", INDEX_HTML) }),
        )
        .route(
            "/app.js",
            get(|| async { asset("text/javascript; charset=utf-8", APP_JS) }),
        )
        .route(
            "/app.css",
            get(|| async { asset("text/css; charset=utf-8", APP_CSS) }),
        )
        .route(
            "/api/percentile",
            post(handle::<crate::api::PercentileRequest>),
        )
        .route("/api/capable", post(handle_capable))
        .route(
            "/api/max-weight",
            post(handle::<crate::api::MaxWeightRequest>),
        )
        .route("/api/predict", post(handle::<crate::api::PredictRequest>))
        .route("/api/niosh", post(handle::<crate::api::NioshRequest>))
        .route("/api/model", post(handle::<crate::api::ModelRequest>))
        .route("/api/motion", post(handle::<MotionRequest>))
        .route("/api/task-toml", post(handle::<TaskFileRequest>))
        .route("/api/report", post(handle::<ReportRequest>))
        .route(
            "/api/analyze",
            post(analyze).layer(DefaultBodyLimit::max(upload_limit)),
        )
        .method_not_allowed_fallback(|method: Method, uri: Uri| async move {
            let allowed = if uri.path().starts_with("/api/") {
                "POST"
            } else {
                "GET"
            };
            json_error(
                StatusCode::METHOD_NOT_ALLOWED,
                format!("method {method} is not allowed for {uri}; use {allowed}"),
            )
        })
        .fallback(|uri: axum::http::Uri| async move {
            json_error(
                StatusCode::NOT_FOUND,
                format!("no such page or endpoint: {uri}"),
            )
        })
        .layer(DefaultBodyLimit::max(limit))
        .layer(axum::middleware::from_fn_with_state(
            state.config.loopback_only,
            same_origin,
        ))
        .layer(axum::middleware::map_response(security_headers))
        .with_state(state)
}

/// Serve `router(config)` on `listener` until the process ends (HTTP/1.1). A connection is
/// closed when a request's headers take longer than [`ServeConfig::header_timeout_s`] to
/// arrive, or it idles that long between requests; at most [`ServeConfig::max_connections`]
/// are open at once. So a client that opens connections and sends nothing, or dribbles its
/// headers (slowloris), holds none of them for good.
pub async fn serve(listener: tokio::net::TcpListener, config: ServeConfig) -> std::io::Result<()> {
    use hyper_util::rt::{TokioIo, TokioTimer};
    use hyper_util::service::TowerToHyperService;
    let header_timeout = Duration::from_secs_f64(config.header_timeout_s.clamp(0.001, 3600.0));
    let connections = Arc::new(Semaphore::new(config.max_connections.max(1)));
    let app = router(config);
    loop {
        let Ok(permit) = connections.clone().acquire_owned().await else {
            return Ok(()); // never closed
        };
        let stream = match listener.accept().await {
            Ok((stream, _)) => stream,
            Err(e) => {
                // As `axum::serve`: a connection that failed before it was accepted is
                // skipped; anything else (e.g. no file descriptor left) is waited out.
                use std::io::ErrorKind::{ConnectionAborted, ConnectionRefused, ConnectionReset};
                if !matches!(
                    e.kind(),
                    ConnectionAborted | ConnectionRefused | ConnectionReset
                ) {
                    tokio::time::sleep(Duration::from_secs(1)).await;
                }
                continue;
            }
        };
        let service = TowerToHyperService::new(app.clone());
        tokio::spawn(async move {
            let _permit = permit;
            let mut http = hyper::server::conn::http1::Builder::new();
            http.timer(TokioTimer::new())
                .header_read_timeout(header_timeout);
            // A connection's failure (its client went away, or timed out) is its own.
            let _ = http.serve_connection(TokioIo::new(stream), service).await;
        });
    }
}

fn asset(content_type: &'static str, text: &'static str) -> Response {
    ([(header::CONTENT_TYPE, content_type)], text).into_response()
}

/// The host of a `Host` header or an origin's authority, without its port, lower-case
/// (`[::1]:8080` → `::1`).
fn host_name(authority: &str) -> String {
    let a = authority.trim();
    let host = if let Some(rest) = a.strip_prefix('[') {
        rest.split(']').next().unwrap_or(rest)
    } else {
        match a.rsplit_once(':') {
            Some((h, port)) if port.bytes().all(|b| b.is_ascii_digit()) => h,
            _ => a,
        }
    };
    host.to_ascii_lowercase()
}

/// Whether `host` (as [`host_name`] gives it) names this machine's loopback.
fn is_loopback_name(host: &str) -> bool {
    host == "localhost"
        || host
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

/// Refuse (403) what only another site's page would send: a `POST` whose `Origin` is not this
/// server's own (`Host`): the API takes any `Content-Type`, so a page elsewhere could make the
/// browser post a search here without asking first, and, when `loopback_only`, any request
/// whose `Host` is not a loopback name (a domain rebound to 127.0.0.1). Requests without the
/// headers (curl, scripts) pass.
async fn same_origin(
    State(loopback_only): State<bool>,
    request: Request,
    next: axum::middleware::Next,
) -> Response {
    let text = |h: &HeaderMap, name: header::HeaderName| {
        h.get(name)
            .map(|v| v.to_str().unwrap_or("\u{fffd}").to_string())
    };
    let host = text(request.headers(), header::HOST);
    let origin = text(request.headers(), header::ORIGIN);
    let posted = request.method() != Method::GET && request.method() != Method::HEAD;
    if loopback_only {
        if let Some(h) = &host {
            if !is_loopback_name(&host_name(h)) {
                return json_error(
                    StatusCode::FORBIDDEN,
                    format!(
                        "Host {h:?} is not this machine: the server listens on a loopback \
                         address only; open it as http://127.0.0.1:PORT/ (or localhost)"
                    ),
                );
            }
        }
    }
    if posted {
        if let Some(origin) = origin {
            let authority = origin
                .strip_prefix("http://")
                .or_else(|| origin.strip_prefix("https://"));
            let same = match (authority, &host) {
                (Some(a), Some(h)) => a.eq_ignore_ascii_case(h.trim()),
                _ => false,
            };
            if !same {
                return json_error(
                    StatusCode::FORBIDDEN,
                    format!(
                        "cross-origin request refused: Origin {origin:?} is not this server \
                         (Host {:?}); only the app's own page may post to it",
                        host.as_deref().unwrap_or("")
                    ),
                );
            }
        }
    }
    next.run(request).await
}

async fn security_headers(mut res: Response) -> Response {
    let h = res.headers_mut();
    h.insert(
        header::CONTENT_SECURITY_POLICY,
        HeaderValue::from_static(CONTENT_SECURITY_POLICY),
    );
    h.insert(
        header::X_CONTENT_TYPE_OPTIONS,
        HeaderValue::from_static("nosniff"),
    );
    h.insert(
        header::REFERRER_POLICY,
        HeaderValue::from_static("no-referrer"),
    );
    h.insert(header::CACHE_CONTROL, HeaderValue::from_static("no-store"));
    res
}

/// `{"error": message}` with `status`.
fn json_error(status: StatusCode, message: impl Into<String>) -> Response {
    let body = serde_json::json!({ "error": message.into() });
    (
        status,
        [(header::CONTENT_TYPE, "application/json")],
        body.to_string(),
    )
        .into_response()
}

fn cached_reply(c: &Cached, cache: &'static str) -> Response {
    let mut b = Response::builder()
        .status(StatusCode::OK)
        .header(header::CONTENT_TYPE, c.content_type)
        .header("x-dynlift-cache", cache);
    if let Some(name) = &c.filename {
        b = b.header(
            header::CONTENT_DISPOSITION,
            format!("attachment; filename=\"{name}\""),
        );
    }
    b.body(Body::from(c.body.clone()))
        .unwrap_or_else(|_| StatusCode::INTERNAL_SERVER_ERROR.into_response())
}

/// A reply as it is cached and sent.
fn to_cached(reply: Reply) -> Result<Cached, String> {
    Ok(match reply {
        Reply::Json(v) => Cached {
            body: Bytes::from(serde_json::to_vec(&v).map_err(|e| e.to_string())?),
            content_type: "application/json",
            filename: None,
        },
        Reply::File {
            content_type,
            filename,
            text,
        } => Cached {
            body: Bytes::from(text),
            content_type,
            filename: Some(filename),
        },
    })
}

/// 409: a newer request from the same page has arrived.
fn superseded(state: &AppState, t: &latest::Ticket) -> Response {
    json_error(
        StatusCode::CONFLICT,
        format!(
            "superseded: this page has sent a newer request (x-dynlift-seq {}); this one was \
             not computed",
            state.latest.newest(t)
        ),
    )
}

/// 503 with `Retry-After`: every solve slot of the kind asked (`long` or not) is taken (and
/// the queue for them is full, or the wait for one too long).
fn busy(state: &AppState, long: bool) -> Response {
    let (n, kind) = if long {
        (
            state.config.max_concurrent_long_searches,
            "long searches (max-weight, report, analyze)",
        )
    } else {
        (state.config.max_concurrent_solves, "searches")
    };
    let mut res = json_error(
        StatusCode::SERVICE_UNAVAILABLE,
        format!(
            "busy: all {n} slots for {kind} are taken and no place in their queue (at most {} \
             waiting, each for at most {} s) came free; try again shortly",
            state.config.max_queued_solves, state.config.queue_wait_s
        ),
    );
    res.headers_mut()
        .insert(header::RETRY_AFTER, HeaderValue::from_static("1"));
    res
}

/// A slot of the kind asked (`long` or not): at once if one is free, else after waiting in a
/// first-come-first-served queue of at most [`ServeConfig::max_queued_solves`] requests for at
/// most [`ServeConfig::queue_wait_s`]; otherwise 503. With no slots at all, 503 at once.
async fn slot(
    state: &Arc<AppState>,
    long: bool,
) -> Result<tokio::sync::OwnedSemaphorePermit, Response> {
    use std::sync::atomic::Ordering;
    let (slots, max) = if long {
        (
            &state.long_solves,
            state.config.max_concurrent_long_searches,
        )
    } else {
        (&state.solves, state.config.max_concurrent_solves)
    };
    if let Ok(p) = slots.clone().try_acquire_owned() {
        return Ok(p);
    }
    if max == 0 {
        return Err(busy(state, long));
    }
    // A place in the queue, left however the request ends: refused at once, answered, timed
    // out, or its future dropped mid-wait (its client went away). A count left behind would
    // make the queue look full for good.
    struct Place<'a>(&'a std::sync::atomic::AtomicUsize);
    impl Drop for Place<'_> {
        fn drop(&mut self) {
            self.0.fetch_sub(1, Ordering::SeqCst);
        }
    }
    let queued = &state.queued[usize::from(long)];
    let ahead = queued.fetch_add(1, Ordering::SeqCst);
    let _place = Place(queued);
    if ahead >= state.config.max_queued_solves {
        return Err(busy(state, long));
    }
    let wait = Duration::from_secs_f64(state.config.queue_wait_s.clamp(0.0, 3600.0));
    let got = tokio::time::timeout(wait, slots.clone().acquire_owned()).await;
    match got {
        Ok(Ok(p)) => Ok(p),
        _ => Err(busy(state, long)),
    }
}

/// The request's body, read in full within [`ServeConfig::body_timeout_s`] (408 after it: the
/// client sent its headers, then dribbled or withheld the body), or the answer to a body that
/// could not be read (413 names the limit, `limit` bytes; at once where the Content-Length
/// header already says more).
async fn read_body(state: &AppState, request: Request, limit: usize) -> Result<Bytes, Response> {
    use axum::extract::FromRequest;
    // A body declared larger than the limit is refused at once, unread (it was awaited until
    // the body timeout and then answered 408); the connection closes, as the body is left.
    let declared = request
        .headers()
        .get(header::CONTENT_LENGTH)
        .and_then(|v| v.to_str().ok())
        .and_then(|v| v.trim().parse::<u64>().ok());
    if declared.is_some_and(|n| n > limit as u64) {
        let mut res = json_error(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("request body: larger than the limit of {limit} bytes"),
        );
        res.headers_mut()
            .insert(header::CONNECTION, HeaderValue::from_static("close"));
        return Err(res);
    }
    let secs = state.config.body_timeout_s.clamp(0.001, 3600.0);
    match tokio::time::timeout(
        Duration::from_secs_f64(secs),
        Bytes::from_request(request, &()),
    )
    .await
    {
        Ok(body) => body_bytes(body, limit),
        Err(_) => {
            let mut res = json_error(
                StatusCode::REQUEST_TIMEOUT,
                format!("request body: not received in full within {secs} s"),
            );
            res.headers_mut()
                .insert(header::CONNECTION, HeaderValue::from_static("close"));
            Err(res)
        }
    }
}

/// The body, or the answer to a body that could not be read (413 names the limit).
fn body_bytes(body: Result<Bytes, BytesRejection>, limit: usize) -> Result<Bytes, Response> {
    match body {
        Ok(b) => Ok(b),
        Err(e) if e.status() == StatusCode::PAYLOAD_TOO_LARGE => Err(json_error(
            StatusCode::PAYLOAD_TOO_LARGE,
            format!("request body: larger than the limit of {limit} bytes"),
        )),
        Err(e) => Err(json_error(
            e.status(),
            format!("request body: {}", e.body_text()),
        )),
    }
}

/// What a computation off the async threads came to.
enum Outcome<T> {
    Done(crate::error::Result<T>),
    Superseded,
}

/// Sets its [`Cancel`] when dropped while still armed: the request's future was dropped (the
/// client closed the connection, e.g. the page aborted the request on a change of inputs)
/// before its computation ended.
struct CancelOnDrop(Option<Cancel>);

impl Drop for CancelOnDrop {
    fn drop(&mut self) {
        if let Some(c) = self.0.take() {
            c.cancel();
        }
    }
}

/// Run `work` off the async threads, holding `permit` until it ends; before it starts, a
/// superseded ticket skips it. `work` gets a [`Cancel`] that is set when a newer request of
/// the same page arrives (see [`latest`]), when the request is dropped (its client went away:
/// the page aborts its requests as soon as its inputs change) or when the request deadline
/// passes, so a search nobody waits for stops within a solver iteration and frees its slot.
/// Answers 503 after the deadline.
async fn run_blocking<T: Send + 'static>(
    state: &Arc<AppState>,
    permit: Option<tokio::sync::OwnedSemaphorePermit>,
    ticket: Option<latest::Ticket>,
    work: impl FnOnce(&Cancel) -> crate::error::Result<T> + Send + 'static,
) -> Result<Outcome<T>, Response> {
    let st = state.clone();
    let cancel = Cancel::new();
    let stop = cancel.clone();
    let mut on_drop = CancelOnDrop(Some(cancel.clone()));
    let job = tokio::task::spawn_blocking(move || {
        // The slot is held until the search ends, even if the request has been answered.
        let _permit = permit;
        if let Some(t) = &ticket {
            if !st.latest.is_current(t) {
                return Outcome::Superseded;
            }
            st.latest.started(t, &cancel);
        }
        let result = work(&cancel);
        if let Some(t) = &ticket {
            st.latest.finished(t, &cancel);
            if matches!(result, Err(crate::error::Error::Cancelled)) && !st.latest.is_current(t) {
                return Outcome::Superseded;
            }
        }
        Outcome::Done(result)
    });
    let deadline = Duration::from_secs_f64(state.config.request_deadline_s.max(0.001));
    let ended = tokio::time::timeout(deadline, job).await;
    if ended.is_ok() {
        on_drop.0 = None;
    }
    match ended {
        Ok(Ok(o)) => Ok(o),
        Ok(Err(_)) => Err(json_error(
            StatusCode::INTERNAL_SERVER_ERROR,
            "internal error: the computation stopped unexpectedly",
        )),
        Err(_) => {
            // Nobody waits for the answer any more: stop the search.
            stop.cancel();
            Err(json_error(
                StatusCode::SERVICE_UNAVAILABLE,
                format!(
                    "the computation took longer than {} s",
                    state.config.request_deadline_s
                ),
            ))
        }
    }
}

/// The status of a library error: 422 for bad input, 500 otherwise.
fn error_status(e: &crate::error::Error) -> StatusCode {
    if e.is_input() {
        StatusCode::UNPROCESSABLE_ENTITY
    } else {
        StatusCode::INTERNAL_SERVER_ERROR
    }
}

/// A request's body parsed and checked (400 for malformed JSON, 422 for the wrong shape or
/// out-of-range values).
async fn parse<E: Endpoint>(state: &AppState, body: Request) -> Result<E, Response> {
    let bytes = read_body(state, body, state.config.max_body_bytes).await?;
    let mut json = serde_json::Deserializer::from_slice(&bytes);
    let parsed = serde_path_to_error::deserialize(&mut json)
        .map_err(|e| {
            if number_out_of_range(e.inner()) {
                // Valid JSON whose value no f64 holds: a value out of range, as 2000 N is.
                let message = format!(
                    "{}: the number's magnitude is beyond what a 64-bit float holds (about \
                     1.8e308), far outside the field's allowed range (docs/TASK_FORMAT.md)",
                    body_message(&e)
                );
                (serde_json::error::Category::Data, message)
            } else {
                (e.inner().classify(), body_message(&e))
            }
        })
        .and_then(|r: E| {
            // Nothing but whitespace may follow (as `serde_json::from_slice` checks).
            json.end()
                .map(|()| r)
                .map_err(|e| (e.classify(), format!("request body: {e}")))
        });
    let mut request = match parsed {
        Ok(r) => r,
        Err((category, message)) => {
            let status = match category {
                serde_json::error::Category::Data => StatusCode::UNPROCESSABLE_ENTITY,
                _ => StatusCode::BAD_REQUEST,
            };
            return Err(json_error(status, message));
        }
    };
    if let Some(message) = unknown_field(&bytes, &request) {
        return Err(json_error(StatusCode::UNPROCESSABLE_ENTITY, message));
    }
    if let Err(e) = request.prepare(&state.config) {
        return Err(json_error(error_status(&e), e.to_string()));
    }
    Ok(request)
}

/// Whether `e` is serde_json's refusal of a number too large for an f64 (`1e400`). JSON's
/// grammar allows the number, so it is classified as syntax; serde_json offers no error code
/// for it, only the message, which `a_number_beyond_f64_gets_422_naming_the_field` (tests/serve.rs)
/// pins.
fn number_out_of_range(e: &serde_json::Error) -> bool {
    e.to_string().starts_with("number out of range")
}

/// The message of a body that does not parse: `request body: FIELD: what is wrong at line L
/// column C`, the field being its path (`task.optimisation.grid_points`), as a task file's
/// error names the field (none when the body is wrong as a whole).
fn body_message(e: &serde_path_to_error::Error<serde_json::Error>) -> String {
    let path = e.path().to_string();
    if path == "." || path.is_empty() {
        format!("request body: {}", e.inner())
    } else {
        format!("request body: {path}: {}", e.inner())
    }
}

/// The message for the first top-level field of the body (a JSON object) that `request` has
/// none of. The request types take their options with defaults and, unlike the task's
/// tables, ignore unknown fields; a misspelt option (`"perjoint": false`) would be dropped and
/// the request answered with the option's default: an answer for other inputs than those
/// sent.
fn unknown_field<E: serde::Serialize>(bytes: &[u8], request: &E) -> Option<String> {
    // The sent values are skipped, not parsed: a value no `Value` holds (`"x": 1e400`) must not
    // make the check pass.
    let sent: std::collections::BTreeMap<String, serde::de::IgnoredAny> =
        serde_json::from_slice(bytes).ok()?;
    let serde_json::Value::Object(known) = serde_json::to_value(request).ok()? else {
        return None;
    };
    let unknown = sent.keys().find(|k| !known.contains_key(k.as_str()))?;
    let expected: Vec<String> = known.keys().map(|k| format!("`{k}`")).collect();
    Some(format!(
        "request body: unknown field `{unknown}`, expected one of {}",
        expected.join(", ")
    ))
}

/// The request's ticket, recorded; 409 if a newer request of its page has arrived.
fn arrive(state: &AppState, headers: &HeaderMap) -> Result<Option<latest::Ticket>, Response> {
    let ticket = latest::ticket(headers);
    if let Some(t) = &ticket {
        if !state.latest.arrive(t) {
            return Err(superseded(state, t));
        }
    }
    Ok(ticket)
}

/// The cache key of a (checked) request.
fn cache_key<E: Endpoint>(request: &E) -> Result<String, Response> {
    serde_json::to_string(request)
        .map(|k| format!("{} {k}", E::PATH))
        .map_err(|e| json_error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))
}

/// One API call: parse, check, look up the cache, run the `api::…` function off the async
/// threads under the solve cap and the deadline (unless superseded), cache and answer.
async fn handle<E: Endpoint>(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
    body: Request,
) -> Response {
    let answered = async {
        let request: E = parse(&state, body).await?;
        let ticket = arrive(&state, &headers)?;
        let key = cache_key(&request)?;
        answer(&state, request, key, ticket).await
    };
    match answered.await {
        Ok((c, cache)) => cached_reply(&c, cache),
        Err(res) => res,
    }
}

/// The answer to a checked request (its cache key `key`): from the cache, from the identical
/// request being computed, or computed here (under the solve caps, unless superseded) and
/// cached; with how it came (`x-dynlift-cache`: `hit`, `shared` or `miss`).
async fn answer<E: Endpoint>(
    state: &Arc<AppState>,
    request: E,
    key: String,
    ticket: Option<latest::Ticket>,
) -> Result<(Cached, &'static str), Response> {
    if let Some(hit) = state.cache.get(&key) {
        return Ok((hit, "hit"));
    }
    let deadline = Duration::from_secs_f64(state.config.request_deadline_s.max(0.001));
    let leader = match state.share(&key) {
        Share::Hit(hit) => return Ok((hit, "hit")),
        Share::Join(rx) => match joined(rx, deadline).await {
            Some(c) => return Ok((c, "shared")),
            // The identical request failed or was cancelled: compute it here.
            None => None,
        },
        Share::Lead(l) => Some(l),
    };
    let permit = if E::HEAVY || E::LONG {
        Some(slot(state, E::LONG).await?)
    } else {
        None
    };
    let st = state.clone();
    let outcome = run_blocking(state, permit, ticket.clone(), move |cancel| {
        request.run_with(&st.searches, cancel)
    })
    .await?;
    match outcome {
        Outcome::Done(Ok(reply)) => match to_cached(reply) {
            Ok(c) => {
                state.cache.insert(key, c.clone());
                if let Some(l) = &leader {
                    l.tx.send_replace(Some(c.clone()));
                }
                Ok((c, "miss"))
            }
            Err(e) => Err(json_error(StatusCode::INTERNAL_SERVER_ERROR, e)),
        },
        Outcome::Done(Err(e)) => Err(json_error(error_status(&e), e.to_string())),
        Outcome::Superseded => Err(match &ticket {
            Some(t) => superseded(state, t),
            None => json_error(StatusCode::INTERNAL_SERVER_ERROR, "superseded"),
        }),
    }
}

/// `/api/capable`: each population's share is the certified search against its database, the
/// very search `/api/percentile` runs for the task with that database. So each is asked as
/// that `/api/percentile` request, through the same cache: the page's headline search (the
/// worker's own population) is not run again, and the other populations' searches run side by
/// side, each in its own solve slot. The answer is assembled as `dynlift capable --json` prints
/// it (see [`capable_share`]). `x-dynlift-cache` says `hit` when every search came from the
/// cache, `partial` when some did, else `miss`. A workforce mix is answered by the library's
/// own call.
async fn handle_capable(
    State(state): State<Arc<AppState>>,
    headers: HeaderMap,
    body: Request,
) -> Response {
    let answered = async {
        let request: crate::api::CapableRequest = parse(&state, body).await?;
        let ticket = arrive(&state, &headers)?;
        let key = cache_key(&request)?;
        if request.workforce.is_some() {
            return answer(&state, request, key, ticket).await;
        }
        if let Some(hit) = state.cache.get(&key) {
            return Ok((hit, "hit"));
        }
        let (value, cache) = shared_capable(&state, &request, ticket).await?;
        let c = to_cached(Reply::Json(value))
            .map_err(|e| json_error(StatusCode::INTERNAL_SERVER_ERROR, e))?;
        state.cache.insert(key, c.clone());
        Ok((c, cache))
    };
    match answered.await {
        Ok((c, cache)) => cached_reply(&c, cache),
        Err(res) => res,
    }
}

/// The capable answer of `request` (no workforce) from one `/api/percentile` answer per
/// population, and how they came (see [`handle_capable`]).
async fn shared_capable(
    state: &Arc<AppState>,
    request: &crate::api::CapableRequest,
    ticket: Option<latest::Ticket>,
) -> Result<(serde_json::Value, &'static str), Response> {
    use crate::percentile::capable::default_populations;
    use crate::strength::Population;
    let input = |e: crate::error::Error| json_error(error_status(&e), e.to_string());
    let task = &request.task;
    let subject_population = task.subject_population("task [subject]").map_err(input)?;
    let populations = if request.all {
        Population::ALL.to_vec()
    } else {
        default_populations(task).map_err(input)?
    };
    // Dropped with this request (the page moved on): every search still running is dropped
    // too, and so cancelled.
    let mut searches = tokio::task::JoinSet::new();
    for (i, p) in populations.iter().enumerate() {
        let mut t = task.clone();
        t.strength.database = p.database_name();
        let mut search = crate::api::PercentileRequest::new(t);
        search.per_joint = request.per_joint;
        search.prepare(&state.config).map_err(input)?;
        let key = cache_key(&search)?;
        let (st, ticket) = (state.clone(), ticket.clone());
        searches.spawn(async move { (i, answer(&st, search, key, ticket).await) });
    }
    let mut answers: Vec<Option<Result<(Cached, &'static str), Response>>> =
        populations.iter().map(|_| None).collect();
    while let Some(done) = searches.join_next().await {
        let (i, a) = done.map_err(|_| {
            json_error(
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal error: the computation stopped unexpectedly",
            )
        })?;
        answers[i] = Some(a);
    }
    let mut shares = Vec::new();
    let mut from_cache = 0;
    for (p, a) in populations.iter().zip(answers) {
        let (c, how) = a.unwrap_or_else(|| {
            Err(json_error(
                StatusCode::INTERNAL_SERVER_ERROR,
                "internal error: a search gave no answer",
            ))
        })?;
        from_cache += usize::from(how != "miss");
        let v: serde_json::Value = serde_json::from_slice(&c.body)
            .map_err(|e| json_error(StatusCode::INTERNAL_SERVER_ERROR, e.to_string()))?;
        shares.push(capable_share(*p, &v).map_err(input)?);
    }
    let cache = match from_cache {
        0 => "miss",
        n if n == populations.len() => "hit",
        _ => "partial",
    };
    let value = serde_json::json!({
        "task": task.name,
        "subject_population": subject_population,
        "populations": shares,
        "workforce": serde_json::Value::Null,
    });
    Ok((value, cache))
}

/// One population's share (`crate::percentile::PopulationShare`, as `dynlift capable --json`
/// prints it) from the `/api/percentile` answer against its database: the same fields
/// `population_share` takes from the search (the share is 0 % when no strength up to the
/// search's top makes the lift possible, none when the search failed; each joint's own share
/// 100 − Φ(z) %).
fn capable_share(
    population: crate::strength::Population,
    percentile: &serde_json::Value,
) -> crate::error::Result<serde_json::Value> {
    use serde_json::{json, Value};
    let bad = || crate::error::Error::Numerical("the percentile answer lacks a field".into());
    let status = percentile.get("status").ok_or_else(bad)?;
    let capable_percent = match status.get("kind").and_then(Value::as_str) {
        Some("found" | "feasible_at_lower_bound") => percentile["capable_percent"].clone(),
        Some("infeasible_at_upper_bound") => json!(0.0),
        Some("failed") => Value::Null,
        _ => return Err(bad()),
    };
    let joints: Vec<Value> = percentile["per_joint"]
        .as_array()
        .ok_or_else(bad)?
        .iter()
        .map(|j| {
            let z = j["z"].as_f64();
            json!({
                "joint": j["joint"],
                "z": j["z"],
                "capable_percent": z.map(|z| 100.0 - crate::strength::percentile_from_z(z)),
            })
        })
        .collect();
    Ok(json!({
        "population": population,
        "used": percentile.get("population").ok_or_else(bad)?,
        "status": status,
        "z": percentile["z"],
        "capable_percent": capable_percent,
        "joints": joints,
        "solves": percentile.get("solves").ok_or_else(bad)?,
    }))
}

/// `/api/analyze?format=…&mass_kg=…&box_weight_n=…`: the uploaded trial (the body, in memory)
/// analysed as `dynlift analyze --json` does.
async fn analyze(State(state): State<Arc<AppState>>, uri: Uri, body: Request) -> Response {
    let bytes = match read_body(&state, body, state.config.max_upload_bytes).await {
        Ok(b) => b,
        Err(res) => return res,
    };
    let options = match upload::AnalyzeOptions::from_query(uri.query()) {
        Ok(o) => o,
        Err(e) => return json_error(error_status(&e), e.to_string()),
    };
    let permit = match slot(&state, true).await {
        Ok(p) => p,
        Err(res) => return res,
    };
    let outcome = run_blocking(&state, Some(permit), None, move |_| {
        upload::analyze(&bytes, &options)
    })
    .await;
    match outcome {
        Ok(Outcome::Done(Ok(v))) => match to_cached(Reply::Json(v)) {
            Ok(c) => cached_reply(&c, "none"),
            Err(e) => json_error(StatusCode::INTERNAL_SERVER_ERROR, e),
        },
        Ok(Outcome::Done(Err(e))) => json_error(error_status(&e), e.to_string()),
        Ok(Outcome::Superseded) => json_error(StatusCode::INTERNAL_SERVER_ERROR, "superseded"),
        Err(res) => res,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn host_names_lose_their_port_and_loopback_ones_are_known() {
        assert_eq!(host_name("127.0.0.1:8080"), "127.0.0.1");
        assert_eq!(host_name("[::1]:8080"), "::1");
        assert_eq!(host_name("LocalHost"), "localhost");
        assert_eq!(host_name("evil.example:80"), "evil.example");
        for h in ["localhost", "127.0.0.1", "127.1.2.3", "::1"] {
            assert!(is_loopback_name(h), "{h}");
        }
        for h in [
            "evil.example",
            "localhost.evil.example",
            "0.0.0.0",
            "192.168.1.5",
            "",
        ] {
            assert!(!is_loopback_name(h), "{h}");
        }
    }
}
