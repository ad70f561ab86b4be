//! `dynlift serve`: every endpoint answers what the library answers for the same request, bad
//! bodies get 4xx with a message naming the field, and the page and headers are served. The
//! Router is called in-process (`tower::ServiceExt::oneshot`); no timed assertions.

use axum::body::{to_bytes, Body};
use axum::http::{header, Method, Request, StatusCode};
use axum::Router;
use dynlift::api;
use dynlift::lifting::Task;
use dynlift::serve::{router, ServeConfig, CONTENT_SECURITY_POLICY};
use serde_json::{json, Value};
use std::path::Path;
use tower::ServiceExt;

mod capture_support;

/// The server's cap on a solve's wall time, applied to the direct library calls too so that
/// both solve the same task.
const SOLVE_CAP_S: f64 = 5.0;

fn example_task() -> Task {
    Task::from_file(Path::new("examples/task.toml")).expect("examples/task.toml")
}

/// The example task as the server solves it (the per-solve time cap applied).
fn capped(mut task: Task) -> Task {
    task.optimisation.max_time_s = task.optimisation.max_time_s.min(SOLVE_CAP_S);
    task
}

fn app() -> Router {
    router(ServeConfig {
        max_solve_time_s: SOLVE_CAP_S,
        ..ServeConfig::default()
    })
}

struct Answer {
    status: StatusCode,
    headers: axum::http::HeaderMap,
    body: Vec<u8>,
}

impl Answer {
    fn json(&self) -> Value {
        serde_json::from_slice(&self.body)
            .unwrap_or_else(|e| panic!("not JSON ({e}): {}", String::from_utf8_lossy(&self.body)))
    }
    /// The `error` message of a JSON error answer.
    fn error(&self) -> String {
        self.json()["error"]
            .as_str()
            .unwrap_or_else(|| panic!("no error message: {}", String::from_utf8_lossy(&self.body)))
            .to_string()
    }
}

async fn call(app: &Router, method: Method, path: &str, body: Vec<u8>) -> Answer {
    let req = Request::builder()
        .method(method)
        .uri(path)
        .header(header::CONTENT_TYPE, "application/json")
        .body(Body::from(body))
        .unwrap();
    send(app, req).await
}

/// Send `req` to the app: its status, headers and body.
async fn send(app: &Router, req: Request<Body>) -> Answer {
    let res = app.clone().oneshot(req).await.unwrap();
    let status = res.status();
    let headers = res.headers().clone();
    let body = to_bytes(res.into_body(), usize::MAX)
        .await
        .unwrap()
        .to_vec();
    Answer {
        status,
        headers,
        body,
    }
}

async fn post(app: &Router, path: &str, body: &Value) -> Answer {
    call(app, Method::POST, path, serde_json::to_vec(body).unwrap()).await
}

/// [`post`] as a task of its own, so that a test holds several requests in flight at once
/// (and can drop one, as a client going away does).
fn spawn_post(app: &Router, path: &'static str, body: Value) -> tokio::task::JoinHandle<Answer> {
    let app = app.clone();
    tokio::spawn(async move { post(&app, path, &body).await })
}

/// `base` with the lift's end moved up by k cm: a distinct task for each k.
fn end_raised(base: &Task, k: usize) -> Task {
    let mut task = base.clone();
    task.lift.hand_end.y_m += 0.01 * k as f64;
    task
}

fn assert_security_headers(a: &Answer) {
    assert_eq!(
        a.headers
            .get(header::CONTENT_SECURITY_POLICY)
            .expect("CSP header"),
        CONTENT_SECURITY_POLICY
    );
    assert_eq!(
        a.headers
            .get(header::X_CONTENT_TYPE_OPTIONS)
            .expect("nosniff header"),
        "nosniff"
    );
}

fn rt() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .unwrap()
}

#[test]
fn page_and_its_files_are_served_with_the_security_headers() {
    rt().block_on(async {
        let app = app();
        let page = call(&app, Method::GET, "/", vec![]).await;
        assert_eq!(page.status, StatusCode::OK);
        assert!(page.headers[header::CONTENT_TYPE]
            .to_str()
            .unwrap()
            .starts_with("text/html"));
        let html = String::from_utf8(page.body.clone()).unwrap();
        assert!(html.contains("src=\"/app.js\"") && html.contains("id=\"figure\""));
        assert_security_headers(&page);
        let csp = CONTENT_SECURITY_POLICY;
        assert!(csp.contains("default-src 'self'") && !csp.contains("unsafe"));
        for (path, kind, marker) in [
            ("/app.js", "text/javascript", "AbortController"),
            ("/app.css", "text/css", "#figure"),
        ] {
            let a = call(&app, Method::GET, path, vec![]).await;
            assert_eq!(a.status, StatusCode::OK, "{path}");
            assert!(a.headers[header::CONTENT_TYPE]
                .to_str()
                .unwrap()
                .starts_with(kind));
            assert!(String::from_utf8_lossy(&a.body).contains(marker), "{path}");
            assert_security_headers(&a);
        }
        let missing = call(&app, Method::GET, "/nothing-here", vec![]).await;
        assert_eq!(missing.status, StatusCode::NOT_FOUND);
        assert!(missing.error().contains("/nothing-here"));
        assert_security_headers(&missing);
        let wrong_method = call(&app, Method::GET, "/api/percentile", vec![]).await;
        assert_eq!(wrong_method.status, StatusCode::METHOD_NOT_ALLOWED);
        // A 405 is an error like the others: JSON saying what to use (it had no body).
        assert!(
            wrong_method.error().contains("use POST"),
            "{}",
            wrong_method.error()
        );
        assert_eq!(wrong_method.headers[header::ALLOW], "POST");
        assert_security_headers(&wrong_method);
        let wrong_method = call(&app, Method::DELETE, "/", vec![]).await;
        assert_eq!(wrong_method.status, StatusCode::METHOD_NOT_ALLOWED);
        assert!(wrong_method.error().contains("use GET"));
    });
}

#[test]
fn another_sites_posts_and_a_rebound_host_are_refused() {
    let task = serde_json::to_value(example_task()).unwrap();
    let body = serde_json::to_vec(&json!({ "task": task })).unwrap();
    let niosh = |host: Option<&str>, origin: Option<&str>| {
        let mut req = Request::builder().method(Method::POST).uri("/api/niosh");
        if let Some(h) = host {
            req = req.header(header::HOST, h);
        }
        if let Some(o) = origin {
            req = req.header(header::ORIGIN, o);
        }
        req.body(Body::from(body.clone())).unwrap()
    };
    rt().block_on(async {
        let app = app();
        // The app's own page, and clients that send no Origin (curl, scripts).
        for (host, origin) in [
            (Some("127.0.0.1:8080"), Some("http://127.0.0.1:8080")),
            (Some("localhost:8080"), Some("http://localhost:8080")),
            (Some("[::1]:8080"), Some("http://[::1]:8080")),
            (Some("127.0.0.1:8080"), None),
            (None, None),
        ] {
            let a = send(&app, niosh(host, origin)).await;
            assert_eq!(a.status, StatusCode::OK, "{host:?} {origin:?}");
        }
        // A page elsewhere posting here (the API takes any Content-Type, so the browser asks
        // nothing first), or a sandboxed one.
        for origin in ["http://evil.example", "null", "http://127.0.0.1:9999"] {
            let a = send(&app, niosh(Some("127.0.0.1:8080"), Some(origin))).await;
            assert_eq!(a.status, StatusCode::FORBIDDEN, "{origin}");
            assert!(
                a.error().starts_with("cross-origin request refused"),
                "{}",
                a.error()
            );
            assert_security_headers(&a);
        }
        // A domain rebound to 127.0.0.1: its page is "same-origin" with itself, but its Host
        // is not this machine's loopback.
        let a = send(
            &app,
            niosh(Some("evil.example:8080"), Some("http://evil.example:8080")),
        )
        .await;
        assert_eq!(a.status, StatusCode::FORBIDDEN);
        assert!(a.error().contains("loopback"), "{}", a.error());
        // Listening for other machines (`--host 0.0.0.0`), any Host may reach it, but another
        // site's page still may not post.
        let open = router(ServeConfig {
            loopback_only: false,
            ..ServeConfig::default()
        });
        let a = send(
            &open,
            niosh(Some("192.168.1.5:8080"), Some("http://192.168.1.5:8080")),
        )
        .await;
        assert_eq!(a.status, StatusCode::OK);
        let a = send(
            &open,
            niosh(Some("192.168.1.5:8080"), Some("http://evil.example")),
        )
        .await;
        assert_eq!(a.status, StatusCode::FORBIDDEN);
    });
}

#[test]
fn misspelt_request_options_are_refused_not_answered_with_their_default() {
    let task = serde_json::to_value(example_task()).unwrap();
    rt().block_on(async {
        // No solve slot: a misspelt option that slipped through would get 503, not a search.
        let app = router(ServeConfig {
            max_concurrent_solves: 0,
            max_concurrent_long_searches: 0,
            ..ServeConfig::default()
        });
        for (path, body, field) in [
            (
                "/api/percentile",
                json!({ "task": task, "perjoint": false }),
                "perjoint",
            ),
            ("/api/capable", json!({ "task": task, "al": true }), "al"),
            (
                "/api/max-weight",
                json!({ "task": task, "z": 0.0, "tolerance": 2.0 }),
                "tolerance",
            ),
            (
                "/api/predict",
                json!({ "task": task, "z": 0.0, "Z": 1.0 }),
                "Z",
            ),
            (
                "/api/niosh",
                json!({ "task": task, "frequency": 5.0 }),
                "frequency",
            ),
            (
                "/api/model",
                json!({ "subject": task["subject"], "sourc": "me" }),
                "sourc",
            ),
        ] {
            let a = post(&app, path, &body).await;
            assert_eq!(
                a.status,
                StatusCode::UNPROCESSABLE_ENTITY,
                "{path}: {}",
                a.error()
            );
            assert!(
                a.error().starts_with(&format!(
                    "request body: unknown field `{field}`, expected one of"
                )),
                "{path}: {}",
                a.error()
            );
        }
        // The options it knows are listed.
        let a = post(
            &app,
            "/api/percentile",
            &json!({ "task": task, "perjoint": false }),
        )
        .await;
        assert!(a.error().contains("`per_joint`"), "{}", a.error());
    });
}

#[test]
fn a_value_of_the_wrong_type_is_named_by_its_field() {
    let task = serde_json::to_value(example_task()).unwrap();
    rt().block_on(async {
        let app = app();
        let mut odd = task.clone();
        odd["optimisation"]["grid_points"] = json!(31.5);
        for (path, body, says) in [
            (
                "/api/niosh",
                json!({ "task": odd }),
                "request body: task.optimisation.grid_points: invalid type: floating point `31.5`",
            ),
            (
                "/api/predict",
                json!({ "task": task, "z": "1" }),
                "request body: z: invalid type: string \"1\"",
            ),
            (
                "/api/niosh",
                json!({ "task": task, "coupling": "bad" }),
                "request body: coupling: unknown variant `bad`",
            ),
        ] {
            let a = post(&app, path, &body).await;
            assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{path}");
            assert!(a.error().starts_with(says), "{path}: {}", a.error());
        }
        // Trailing characters after the request are still refused.
        let mut body = serde_json::to_vec(&json!({ "task": task })).unwrap();
        body.extend_from_slice(b" x");
        let a = call(&app, Method::POST, "/api/niosh", body).await;
        assert_eq!(a.status, StatusCode::BAD_REQUEST, "{}", a.error());
        assert!(a.error().contains("trailing characters"), "{}", a.error());
    });
}

/// `serve` on a free loopback port with `config`, in a runtime of its own on a thread of its
/// own: its address.
fn serve_in_background(config: ServeConfig) -> std::net::SocketAddr {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let runtime = rt();
        runtime.block_on(async move {
            let listener = tokio::net::TcpListener::bind("127.0.0.1:0").await.unwrap();
            tx.send(listener.local_addr().unwrap()).unwrap();
            dynlift::serve::serve(listener, config).await.unwrap();
        });
    });
    rx.recv().unwrap()
}

/// Everything the server sends on `stream` until it closes the connection (a read timeout
/// only guards against a server that never does).
fn read_until_closed(stream: &mut std::net::TcpStream) -> String {
    use std::io::Read;
    stream
        .set_read_timeout(Some(std::time::Duration::from_secs(120)))
        .unwrap();
    let mut got = Vec::new();
    stream
        .read_to_end(&mut got)
        .expect("the server closes the connection");
    String::from_utf8_lossy(&got).into_owned()
}

#[test]
fn a_client_that_withholds_its_headers_or_body_is_cut_off() {
    use std::io::Write;
    let addr = serve_in_background(ServeConfig {
        header_timeout_s: 0.2,
        body_timeout_s: 0.2,
        ..ServeConfig::default()
    });
    // Headers begun, never ended (slowloris): the connection is closed, unanswered.
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.write_all(b"POST /api/niosh HTTP/1.1\r\nHost: 127.0.0.1\r\n")
        .unwrap();
    assert_eq!(read_until_closed(&mut s), "");
    // A connection that sends nothing at all is closed too.
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    assert_eq!(read_until_closed(&mut s), "");
    // Headers sent, the body promised but withheld: 408 with a message, then closed.
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.write_all(b"POST /api/niosh HTTP/1.1\r\nHost: 127.0.0.1\r\nContent-Length: 100\r\n\r\n{\"ta")
        .unwrap();
    let answer = read_until_closed(&mut s);
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
    assert!(
        answer.contains("request body: not received in full within 0.2 s"),
        "{answer}"
    );
    assert!(answer.contains("nosniff"), "{answer}");
    // The same for an upload.
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.write_all(
        b"POST /api/analyze?format=trc&mass_kg=75&box_weight_n=100 HTTP/1.1\r\nHost: 127.0.0.1\r\n\
          Content-Length: 100000\r\n\r\nPathFileType",
    )
    .unwrap();
    let answer = read_until_closed(&mut s);
    assert!(answer.starts_with("HTTP/1.1 408"), "{answer}");
    // A body declared beyond the limit is refused at once with 413 (it waited for the body,
    // then 408), for a request and for an upload.
    for head in [
        "POST /api/niosh HTTP/1.1",
        "POST /api/analyze?format=trc&mass_kg=75&box_weight_n=100 HTTP/1.1",
    ] {
        let mut s = std::net::TcpStream::connect(addr).unwrap();
        s.write_all(
            format!("{head}\r\nHost: 127.0.0.1\r\nContent-Length: 1000000000000\r\n\r\n{{")
                .as_bytes(),
        )
        .unwrap();
        let answer = read_until_closed(&mut s);
        assert!(answer.starts_with("HTTP/1.1 413"), "{head}: {answer}");
        assert!(answer.contains("larger than the limit of"), "{answer}");
    }
    // A whole request is answered as ever.
    let mut s = std::net::TcpStream::connect(addr).unwrap();
    s.write_all(b"GET / HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n")
        .unwrap();
    let answer = read_until_closed(&mut s);
    assert!(answer.starts_with("HTTP/1.1 200"), "{answer}");
    assert!(answer.contains("<!doctype html>"));
}

#[test]
fn percentile_endpoint_answers_what_the_library_answers_and_caches_it() {
    let task = example_task();
    let direct = api::percentile(&api::PercentileRequest {
        per_joint: false,
        ..api::PercentileRequest::new(capped(task.clone()))
    })
    .unwrap();
    assert!(direct.z.is_some(), "the example task has a z*");
    rt().block_on(async {
        let app = app();
        let body = json!({ "task": task, "per_joint": false });
        let a = post(&app, "/api/percentile", &body).await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        assert_eq!(a.headers["x-dynlift-cache"], "miss");
        assert_security_headers(&a);
        let v = a.json();
        assert_eq!(v["z"].as_f64(), direct.z, "same z as api::percentile");
        assert_eq!(v["percentile"].as_f64(), direct.percentile);
        assert_eq!(v["capable_percent"].as_f64(), direct.capable_percent);
        assert_eq!(v["status"], serde_json::to_value(&direct.status).unwrap());
        assert_eq!(
            v["limiting"],
            serde_json::to_value(&direct.limiting).unwrap()
        );
        assert_eq!(v["task"], "example-s05");
        // As `dynlift percentile --json`: the population it is against.
        assert_eq!(
            v["population"],
            serde_json::to_value(task.population_used()).unwrap()
        );
        // The same request again: from the cache, the same bytes.
        let again = post(&app, "/api/percentile", &body).await;
        assert_eq!(again.status, StatusCode::OK);
        assert_eq!(again.headers["x-dynlift-cache"], "hit");
        assert_eq!(again.body, a.body);
    });
}

/// A percentile answer's wall times set to null (the search's, each evidence entry's and the
/// motion's solve), so that two answers of the same search compare equal.
fn null_wall_times(v: &mut Value) {
    v["time_s"] = json!(null);
    for e in v["evidence"].as_array_mut().unwrap() {
        e["time_s"] = json!(null);
    }
    v["prediction"]["solve_time_s"] = json!(null);
}

/// The page asks for the headline (`per_joint: false`), then for each joint's own z: the second
/// answer builds on the first search (kept by the server) and equals, field for field but the
/// time, the library's one search with each joint's own z, solve count included.
#[test]
fn the_per_joint_request_after_the_headline_answers_what_one_search_answers() {
    let task = example_task();
    let whole = api::percentile(&api::PercentileRequest::new(capped(task.clone()))).unwrap();
    assert_eq!(whole.per_joint.len(), 6);
    let mut want = serde_json::to_value(api::WithPopulation::new(whole, &task)).unwrap();
    rt().block_on(async {
        let app = app();
        let headline = post(
            &app,
            "/api/percentile",
            &json!({ "task": task, "per_joint": false }),
        )
        .await;
        assert_eq!(headline.status, StatusCode::OK);
        assert_eq!(headline.json()["per_joint"], json!([]));
        let joints = post(
            &app,
            "/api/percentile",
            &json!({ "task": task, "per_joint": true }),
        )
        .await;
        assert_eq!(
            joints.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&joints.body)
        );
        let mut got = joints.json();
        // Each evidence entry and the whole search carry their own wall times.
        for v in [&mut got, &mut want] {
            null_wall_times(v);
        }
        assert_eq!(got, want);
    });
}

/// While a box is held in a drag the page asks the direct search; let go, the certified search
/// of the same inputs, which the server starts from that direct search's minimum. The answer is
/// the one a fresh server gives, field for field but the wall times, solve count included; and
/// the direct answer is the library's.
#[test]
fn the_certified_search_after_the_direct_one_answers_what_it_answers_alone() {
    let task = capped(example_task());
    let alone = |body: Value| {
        rt().block_on(async {
            let a = post(&app(), "/api/percentile", &body).await;
            assert_eq!(a.status, StatusCode::OK);
            a.json()
        })
    };
    let certified = json!({ "task": task, "per_joint": false });
    let direct = json!({ "task": task, "per_joint": false, "method": "direct" });
    let (mut want, mut want_direct) = (alone(certified.clone()), alone(direct.clone()));
    rt().block_on(async {
        let app = app();
        let d = post(&app, "/api/percentile", &direct).await;
        assert_eq!(d.status, StatusCode::OK);
        let c = post(&app, "/api/percentile", &certified).await;
        assert_eq!(c.status, StatusCode::OK);
        assert_eq!(c.headers["x-dynlift-cache"], "miss", "computed, not cached");
        let (mut got, mut got_direct) = (c.json(), d.json());
        for v in [&mut got, &mut want, &mut got_direct, &mut want_direct] {
            null_wall_times(v);
        }
        assert_eq!(got["method"], "certified");
        assert!(!got["evidence"].as_array().unwrap().is_empty());
        assert_eq!(got, want);
        assert_eq!(got_direct, want_direct);
    });
}

#[test]
fn capable_endpoint_answers_what_the_library_answers() {
    let task = example_task();
    let direct = |per_joint: bool| {
        let r = api::capable(&api::CapableRequest {
            task: capped(task.clone()),
            all: false,
            workforce: None,
            per_joint,
        })
        .unwrap();
        serde_json::to_value(&r).unwrap()
    };
    let (without, with) = (direct(false), direct(true));
    assert_eq!(without["populations"].as_array().unwrap().len(), 2);
    assert!(
        with["populations"][0]["joints"].as_array().unwrap().len() == 6,
        "{with}"
    );
    rt().block_on(async {
        // Alone: every population's search computed, then the whole answer cached.
        let app = app();
        let body = json!({ "task": task, "per_joint": false });
        let a = post(&app, "/api/capable", &body).await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        assert_eq!(a.headers["x-dynlift-cache"], "miss");
        assert_eq!(
            a.json(),
            without,
            "the same JSON as `dynlift capable --json`"
        );
        let again = post(&app, "/api/capable", &body).await;
        assert_eq!(again.headers["x-dynlift-cache"], "hit");
        assert_eq!(again.body, a.body);
        // After the page's headline search: the worker's own population comes from the cache
        // (the very search /api/percentile ran), the other is computed; the same answer.
        let app = self::app();
        let p = post(&app, "/api/percentile", &body).await;
        assert_eq!(p.status, StatusCode::OK);
        let a = post(&app, "/api/capable", &body).await;
        assert_eq!(a.headers["x-dynlift-cache"], "partial");
        assert_eq!(a.json(), without);
        let own = &a.json()["populations"]
            .as_array()
            .unwrap()
            .iter()
            .find(|s| s["used"] == p.json()["population"])
            .cloned()
            .expect("the worker's own population is among the default two");
        assert_eq!(own["z"], p.json()["z"]);
        assert_eq!(own["solves"], p.json()["solves"]);
        // With each joint's own share (the API's default).
        let a = post(&app, "/api/capable", &json!({ "task": task })).await;
        assert_eq!(a.json(), with);
    });
}

#[test]
fn max_weight_predict_niosh_and_model_endpoints_answer_what_the_library_answers() {
    let task = example_task();
    let mw = api::max_weight(&api::MaxWeightRequest {
        task: capped(task.clone()),
        z: 0.0,
        max_n: 1000.0,
        tolerance_n: 5.0,
        method: Default::default(),
    })
    .unwrap();
    let pred = api::predict(&api::PredictRequest {
        task: capped(task.clone()),
        z: 1.0,
    })
    .unwrap()
    .prediction;
    let niosh = api::niosh(&api::NioshRequest {
        task: task.clone(),
        frequency_lifts_per_min: Some(2.0),
        work_duration_h: None,
        coupling: None,
    })
    .unwrap();
    rt().block_on(async {
        let app = app();
        let a = post(
            &app,
            "/api/max-weight",
            &json!({ "task": task, "z": 0.0, "tolerance_n": 5.0 }),
        )
        .await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        let v = a.json();
        assert_eq!(v["max_weight_n"].as_f64(), mw.max_weight_n);
        assert!(mw.max_weight_n.is_some());
        assert_eq!(v["population"]["database"], "default-male");

        let a = post(&app, "/api/predict", &json!({ "task": task, "z": 1.0 })).await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        let v = a.json();
        assert_eq!(v["status"], serde_json::to_value(pred.status).unwrap());
        assert_eq!(v["objective"].as_f64(), Some(pred.objective));
        assert_eq!(v["x"], serde_json::to_value(&pred.x).unwrap());
        // As `dynlift predict --json`: the population it is against.
        assert_eq!(v["population"]["database"], "default-male");

        let a = post(
            &app,
            "/api/niosh",
            &json!({ "task": task, "frequency_lifts_per_min": 2.0 }),
        )
        .await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        let v = a.json();
        assert_eq!(v["rwl_kg"].as_f64(), Some(niosh.rwl_kg));
        assert_eq!(v["lifting_index"].as_f64(), niosh.lifting_index);
        assert_eq!(v["input"]["frequency_lifts_per_min"].as_f64(), Some(2.0));

        let a = post(
            &app,
            "/api/model",
            &json!({ "subject": { "stature_m": 1.808, "mass_kg": 82.17 } }),
        )
        .await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        let direct = api::model(&api::ModelRequest {
            subject: task.subject,
            source: "subject".into(),
        })
        .unwrap();
        assert_eq!(a.json(), serde_json::to_value(&direct).unwrap());
    });
}

#[test]
fn malformed_and_incomplete_bodies_get_4xx_with_a_message() {
    rt().block_on(async {
        let app = app();
        for path in [
            "/api/percentile",
            "/api/capable",
            "/api/max-weight",
            "/api/predict",
            "/api/niosh",
            "/api/model",
        ] {
            for body in [
                &b"{"[..],
                b"",
                b"not json",
                b"{\"task\": }",
                b"{\"task\": {\"name\": ",
            ] {
                let a = call(&app, Method::POST, path, body.to_vec()).await;
                assert_eq!(a.status, StatusCode::BAD_REQUEST, "{path} {body:?}");
                assert!(a.error().starts_with("request body: "), "{}", a.error());
                assert_security_headers(&a);
            }
            // Well-formed JSON of the wrong shape.
            for body in [json!({}), json!([]), json!({ "task": 5 }), json!(null)] {
                let a = post(&app, path, &body).await;
                assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{path} {body}");
                assert!(a.error().starts_with("request body: "), "{}", a.error());
            }
        }
        let a = post(&app, "/api/percentile", &json!({})).await;
        assert!(a.error().contains("missing field `task`"), "{}", a.error());
        let mut task = serde_json::to_value(example_task()).unwrap();
        task["subject"]["height"] = json!(1.8);
        let a = post(&app, "/api/niosh", &json!({ "task": task })).await;
        assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert!(
            a.error().contains("unknown field `height`"),
            "{}",
            a.error()
        );
    });
}

#[test]
fn out_of_range_values_get_422_naming_the_field() {
    let task = serde_json::to_value(example_task()).unwrap();
    let with = |pointer: &str, value: Value| {
        let mut t = task.clone();
        *t.pointer_mut(pointer).unwrap() = value;
        t
    };
    let cases = [
        (
            "/api/percentile",
            json!({ "task": with("/box/weight_n", json!(2000.0)) }),
            "box.weight_n",
        ),
        (
            "/api/capable",
            json!({ "task": with("/subject/stature_m", json!(3.0)) }),
            "stature",
        ),
        (
            "/api/niosh",
            json!({ "task": with("/lift/duration_s", json!(-1.0)) }),
            "lift.duration_s",
        ),
        (
            "/api/max-weight",
            json!({ "task": with("/lift/hand_end/z_m", json!(9.0)), "z": 0.0 }),
            "lift.hand_end.z_m",
        ),
        ("/api/predict", json!({ "task": task, "z": 9.0 }), "z"),
        (
            "/api/percentile",
            json!({ "task": task, "step": 0.0 }),
            "step",
        ),
        (
            "/api/niosh",
            json!({ "task": task, "frequency_lifts_per_min": 100.0 }),
            "frequency",
        ),
        (
            "/api/model",
            json!({ "subject": { "stature_m": 0.5, "mass_kg": 80.0 } }),
            "stature",
        ),
        // No file-system path comes from a request.
        (
            "/api/percentile",
            json!({ "task": with("/strength/database", json!("/etc/passwd")) }),
            "strength.database",
        ),
    ];
    rt().block_on(async {
        let app = app();
        for (path, body, field) in cases {
            let a = post(&app, path, &body).await;
            assert_eq!(
                a.status,
                StatusCode::UNPROCESSABLE_ENTITY,
                "{path}: {}",
                String::from_utf8_lossy(&a.body)
            );
            let e = a.error();
            assert!(e.contains(field), "{path}: {e:?} does not name {field}");
        }
    });
}

#[test]
fn errors_carry_the_clis_messages_for_the_same_bad_task() {
    // The same out-of-range task as a file for `dynlift percentile` and as a body for
    // `/api/percentile`: the messages agree but for the source (the file's path, "task").
    let text = std::fs::read_to_string("examples/task.toml").unwrap();
    let dir = std::env::temp_dir().join(format!("dynlift-serve-messages-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        ("weight_n = 233.73", "weight_n = 2000.0"),
        ("stature_m = 1.808", "stature_m = 3.1"),
        ("duration_s = 1.44", "duration_s = -1.0"),
    ];
    rt().block_on(async {
        let app = app();
        for (i, (from, to)) in cases.into_iter().enumerate() {
            assert!(text.contains(from), "examples/task.toml has no {from}");
            let bad = text.replace(from, to);
            let file = dir.join(format!("bad{i}.toml"));
            std::fs::write(&file, &bad).unwrap();
            let out = std::process::Command::new(env!("CARGO_BIN_EXE_dynlift"))
                .arg("percentile")
                .arg(&file)
                .output()
                .unwrap();
            assert_eq!(out.status.code(), Some(2), "{to}");
            let stderr = String::from_utf8(out.stderr).unwrap();
            let cli = stderr
                .trim()
                .strip_prefix(&format!("dynlift: error: {}: ", file.display()))
                .unwrap_or_else(|| panic!("{to}: {stderr}"))
                .to_string();
            let task: Value = toml::from_str(&bad).unwrap();
            let a = post(&app, "/api/percentile", &json!({ "task": task })).await;
            assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{to}");
            let served = a.error();
            assert_eq!(
                served.strip_prefix("task: "),
                Some(cli.as_str()),
                "{to}: the server says {served:?}, the CLI {cli:?}"
            );
        }
    });
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn an_oversize_body_gets_413() {
    rt().block_on(async {
        let app = router(ServeConfig {
            max_body_bytes: 1024,
            ..ServeConfig::default()
        });
        let big = format!(
            "{{\"task\": {}, \"pad\": \"{}\"}}",
            serde_json::to_string(&example_task()).unwrap(),
            "x".repeat(4096)
        );
        for path in ["/api/percentile", "/api/niosh", "/api/model"] {
            let a = call(&app, Method::POST, path, big.clone().into_bytes()).await;
            assert_eq!(a.status, StatusCode::PAYLOAD_TOO_LARGE, "{path}");
            assert!(a.error().contains("1024 bytes"), "{}", a.error());
            assert_security_headers(&a);
        }
        // The default limit (256 KiB) too.
        let huge = vec![b' '; 300 * 1024];
        let a = call(&app_default(), Method::POST, "/api/niosh", huge).await;
        assert_eq!(a.status, StatusCode::PAYLOAD_TOO_LARGE);
    });
}

fn app_default() -> Router {
    router(ServeConfig::default())
}

#[test]
fn searches_beyond_the_cap_get_503_and_light_endpoints_still_answer() {
    rt().block_on(async {
        // No solve slot at all: every search is refused at once, never queued.
        let app = router(ServeConfig {
            max_concurrent_solves: 0,
            max_concurrent_long_searches: 0,
            ..ServeConfig::default()
        });
        let task = example_task();
        for (path, body) in [
            ("/api/percentile", json!({ "task": task })),
            ("/api/capable", json!({ "task": task })),
            ("/api/max-weight", json!({ "task": task, "z": 0.0 })),
            ("/api/predict", json!({ "task": task, "z": 0.0 })),
        ] {
            let a = post(&app, path, &body).await;
            assert_eq!(a.status, StatusCode::SERVICE_UNAVAILABLE, "{path}");
            assert!(a.error().starts_with("busy"), "{}", a.error());
            assert_eq!(a.headers[header::RETRY_AFTER], "1");
        }
        let a = post(&app, "/api/niosh", &json!({ "task": task })).await;
        assert_eq!(a.status, StatusCode::OK);
    });
}

/// A request carrying a page's sequence ticket.
async fn post_ticket(app: &Router, path: &str, body: &Value, client: &str, seq: u64) -> Answer {
    let req = Request::builder()
        .method(Method::POST)
        .uri(path)
        .header(header::CONTENT_TYPE, "application/json")
        .header("x-dynlift-client", client)
        .header("x-dynlift-seq", seq.to_string())
        .body(Body::from(serde_json::to_vec(body).unwrap()))
        .unwrap();
    send(app, req).await
}

#[test]
fn motion_endpoint_samples_the_prediction_as_the_library_does() {
    use dynlift::lifting::formulation::{problem_for_task, STRENGTH_JOINTS};
    use dynlift::lifting::predict::time_series;
    use dynlift::lifting::Goal;
    rt().block_on(async {
        let app = app();
        let task = capped(example_task());
        let p = post(
            &app,
            "/api/percentile",
            &json!({ "task": task, "per_joint": false }),
        )
        .await;
        assert_eq!(p.status, StatusCode::OK);
        let pred = &p.json()["prediction"];
        let z = pred["z"].as_f64().unwrap();
        let x: Vec<f64> = serde_json::from_value(pred["x"].clone()).unwrap();
        let a = post(
            &app,
            "/api/motion",
            &json!({ "task": task, "z": z, "x": x }),
        )
        .await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        assert_security_headers(&a);
        let m = a.json();
        // The library's own sampling of the same motion.
        let problem = problem_for_task(&task, Goal::Effort { z }).unwrap();
        let n = (problem.n_points() - 1) * 4 + 1;
        let static_db = dynlift::strength::StrengthDb::builtin("static-male").ok();
        let s = time_series(&problem, &x, n, static_db.as_ref()).unwrap();
        let t: Vec<f64> = serde_json::from_value(m["t"].clone()).unwrap();
        assert_eq!(t, s.t);
        assert_eq!(m["body"].as_array().unwrap().len(), n);
        assert_eq!(m["grf_n"].as_array().unwrap().len(), n);
        assert_eq!(m["zmp_m"].as_array().unwrap().len(), n);
        let joints = m["joints"].as_array().unwrap();
        assert_eq!(joints.len(), 6);
        for (k, (dof, _)) in STRENGTH_JOINTS.iter().enumerate() {
            assert_eq!(joints[k]["joint"], dof.name());
            let tau: Vec<f64> = serde_json::from_value(joints[k]["torque_n_m"].clone()).unwrap();
            let want: Vec<f64> = s.tau.iter().map(|q| q[dof.index()]).collect();
            assert_eq!(tau, want, "{} torque", dof.name());
            let upper: Vec<f64> = serde_json::from_value(joints[k]["upper_n_m"].clone()).unwrap();
            assert_eq!(
                upper,
                s.dynamic_limits.iter().map(|l| l[k].1).collect::<Vec<_>>()
            );
        }
        // The hands start and end where the task puts them.
        let hand = |i: usize| -> [f64; 2] {
            serde_json::from_value(m["body"][i]["hand"].clone()).unwrap()
        };
        let h0 = hand(0);
        let h1 = hand(n - 1);
        assert!((h0[0] - task.lift.hand_start.z_m).abs() < 1e-3, "{h0:?}");
        assert!((h0[1] - task.lift.hand_start.y_m).abs() < 1e-3, "{h0:?}");
        assert!((h1[0] - task.lift.hand_end.z_m).abs() < 1e-3, "{h1:?}");
        assert!((h1[1] - task.lift.hand_end.y_m).abs() < 1e-3, "{h1:?}");
        // A wrong-length or non-finite x is refused, naming it.
        let a = post(
            &app,
            "/api/motion",
            &json!({ "task": task, "z": z, "x": [1.0, 2.0] }),
        )
        .await;
        assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert!(a.error().contains("x: 2 values"), "{}", a.error());
        let a = post(
            &app,
            "/api/motion",
            &json!({ "task": task, "z": 7.0, "x": x }),
        )
        .await;
        assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert!(a.error().contains("z"), "{}", a.error());
        // Values far beyond the variables' bounds were sampled into a motion of NaN (200,
        // every point null); they are refused, naming the first.
        let mut far = x.clone();
        far[3] = 1e308;
        let a = post(
            &app,
            "/api/motion",
            &json!({ "task": task, "z": z, "x": far }),
        )
        .await;
        assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert!(
            a.error()
                .starts_with("request: x[3]: 1e308 is outside the allowed range"),
            "{}",
            a.error()
        );
    });
}

#[test]
fn task_toml_download_reads_back_as_the_same_task() {
    rt().block_on(async {
        let app = app();
        let mut task = example_task();
        task.name = "my lift/../x".into();
        // A name that would leave a directory is refused as the CLI refuses it.
        let a = post(&app, "/api/task-toml", &json!({ "task": task })).await;
        assert_eq!(
            a.status,
            StatusCode::UNPROCESSABLE_ENTITY,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        assert!(a.error().contains("name"), "{}", a.error());
        task.name = "my lift".into();
        let a = post(&app, "/api/task-toml", &json!({ "task": task })).await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        assert_security_headers(&a);
        assert_eq!(
            a.headers[header::CONTENT_DISPOSITION],
            "attachment; filename=\"my_lift.toml\""
        );
        let text = String::from_utf8(a.body.clone()).unwrap();
        let back = Task::from_toml_str(&text, "download").unwrap();
        let mut want = task.clone();
        want.base_dir = None;
        assert_eq!(back, want);
    });
}

#[test]
fn report_download_is_the_html_report_of_the_task() {
    rt().block_on(async {
        let app = app();
        let task = capped(example_task());
        let a = post(&app, "/api/report", &json!({ "task": task })).await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        assert_security_headers(&a);
        assert!(a.headers[header::CONTENT_TYPE]
            .to_str()
            .unwrap()
            .starts_with("text/html"));
        assert_eq!(
            a.headers[header::CONTENT_DISPOSITION],
            format!("attachment; filename=\"{}-report.html\"", task.name)
        );
        let html = String::from_utf8(a.body.clone()).unwrap();
        assert!(
            html.starts_with("<!doctype html>") || html.starts_with("<!DOCTYPE html>"),
            "{}",
            &html[..100]
        );
        // The report's z is the library's percentile search's (the default method).
        let r = api::percentile(&api::PercentileRequest::new(task.clone())).unwrap();
        let z = r.z.unwrap();
        let shown = format!("data-z=\"{z:.4}\"");
        assert!(html.contains(&shown), "the report does not carry {shown}");
    });
}

fn fixture(name: &str) -> Vec<u8> {
    std::fs::read(Path::new("tests/fixtures/markers").join(name)).unwrap()
}

async fn upload(app: &Router, query: &str, body: Vec<u8>) -> Answer {
    call(app, Method::POST, &format!("/api/analyze?{query}"), body).await
}

#[test]
fn analyze_endpoint_answers_what_dynlift_analyze_prints_for_every_format() {
    let bin = env!("CARGO_BIN_EXE_dynlift");
    rt().block_on(async {
        let app = app();
        for (file, format) in [
            ("lift.c3d", "c3d"),
            ("lift.trc", "trc"),
            ("lift_motive.csv", "motive-csv"),
        ] {
            let a = upload(
                &app,
                &format!("format={format}&name={file}&mass_kg=75&box_weight_n=100"),
                fixture(file),
            )
            .await;
            assert_eq!(
                a.status,
                StatusCode::OK,
                "{file}: {}",
                String::from_utf8_lossy(&a.body)
            );
            assert_security_headers(&a);
            let served = a.json();
            let out = std::process::Command::new(bin)
                .args(["analyze", &format!("tests/fixtures/markers/{file}")])
                .args(["--mass", "75", "--box-weight", "100", "--json"])
                .output()
                .unwrap();
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            // The CLI names the file by its path, the server by its name.
            let cli_text = String::from_utf8(out.stdout).unwrap();
            let cli: Value =
                serde_json::from_str(&cli_text.replace("tests/fixtures/markers/", "")).unwrap();
            assert_eq!(served["source"], file);
            assert_eq!(served["repetitions"].as_array().unwrap().len(), 1);
            assert_eq!(served, cli, "{file}: the server and the CLI differ");
        }
    });
}

/// `dynlift analyze` on `args` (after the trial file): its `--json` answer, with `prefix` (the
/// directory the CLI names its files by) taken out of the text.
fn cli_analyze(args: &[&str], prefix: &str) -> Value {
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_dynlift"))
        .arg("analyze")
        .args(args)
        .arg("--json")
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_str(&String::from_utf8(out.stdout).unwrap().replace(prefix, "")).unwrap()
}

/// A trial with force plates, uploaded as the page sends it (the trial, then the plate file,
/// in one body; `plate=BYTES:NAME`), gets `dynlift analyze --plates`'s answer: every
/// repetition with the measured-vs-predicted GRF comparison. A C3D plate file and a C3D
/// trial's own plates (`plate=trial`) go the CLI's way too.
#[test]
fn analyze_with_force_plates_answers_what_dynlift_analyze_plates_prints() {
    use capture_support::*;
    use dynlift::model::{Model, SubjectSpec};
    let model = Model::new(&SubjectSpec::male(1.80, 80.0)).unwrap();
    let g = generate(&model, 100.0, 2, 15.0, 21);
    let lab = Lab::y_up(20.0);
    let trial = markers(&model, &g, &lab, LAB_NOISE, true, 21);
    let dir = std::env::temp_dir().join(format!("dynlift-serve-plates-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let take = write_motive(&trial, MotiveLayout::V1_22).into_bytes();
    let plate = write_motive_plate_csv(&plate_samples(&model, &g, &lab, 10), 10, &lab).into_bytes();
    std::fs::write(dir.join("take.csv"), &take).unwrap();
    std::fs::write(dir.join("take_plate.csv"), &plate).unwrap();
    let w = (15.0 * 9.81f64).to_string();
    let prefix = format!("{}/", dir.display());
    rt().block_on(async {
        let app = app();
        let body: Vec<u8> = take.iter().chain(&plate).copied().collect();
        let a = upload(
            &app,
            &format!(
                "format=motive-csv&name=take.csv&mass_kg=80&stature_m=1.8&box_weight_n={w}\
                 &max_gap_s=0.5&plate={}:take_plate.csv",
                plate.len()
            ),
            body,
        )
        .await;
        assert_eq!(
            a.status,
            StatusCode::OK,
            "{}",
            String::from_utf8_lossy(&a.body)
        );
        let served = a.json();
        let take_path = dir.join("take.csv");
        let plate_path = dir.join("take_plate.csv");
        let cli = cli_analyze(
            &[
                take_path.to_str().unwrap(),
                "--mass",
                "80",
                "--stature",
                "1.8",
                "--box-weight",
                &w,
                "--max-gap",
                "0.5",
                "--plates",
                plate_path.to_str().unwrap(),
            ],
            &prefix,
        );
        let reps = served["repetitions"].as_array().unwrap();
        assert_eq!(reps.len(), 2, "{served}");
        for r in reps {
            let p = &r["analysis"]["plates"];
            assert!(
                p["rms_vertical_pct_of_measured"].as_f64().unwrap() < 10.0,
                "the plates' comparison: {p}"
            );
        }
        assert!(
            served["warnings"].to_string().contains("duplicate"),
            "the plate file's warning: {}",
            served["warnings"]
        );
        assert_eq!(served, cli, "the server and `analyze --plates` differ");
        // Without the plate the same trial has no comparison: the plates were used.
        let a = upload(
            &app,
            &format!(
                "format=motive-csv&name=take.csv&mass_kg=80&stature_m=1.8&box_weight_n={w}\
                 &max_gap_s=0.5"
            ),
            take.clone(),
        )
        .await;
        assert_eq!(a.status, StatusCode::OK);
        assert!(a.json()["repetitions"][0]["analysis"]["plates"].is_null());

        // A C3D plate file (ezc3d's type-2 platform) with the TRC fixture, and two of them.
        let c3d_plate = fixture("ezc3d/ezc3d_plate.c3d");
        let trc = fixture("lift.trc");
        for copies in [1, 2] {
            let mut body = trc.clone();
            let mut query = "format=trc&name=lift.trc&mass_kg=75&box_weight_n=100".to_string();
            let mut args = vec![
                "tests/fixtures/markers/lift.trc",
                "--mass",
                "75",
                "--box-weight",
                "100",
            ];
            for _ in 0..copies {
                body.extend_from_slice(&c3d_plate);
                query += &format!("&plate={}:ezc3d/ezc3d_plate.c3d", c3d_plate.len());
                args.extend(["--plates", "tests/fixtures/markers/ezc3d/ezc3d_plate.c3d"]);
            }
            let a = upload(&app, &query, body).await;
            assert_eq!(
                a.status,
                StatusCode::OK,
                "{}",
                String::from_utf8_lossy(&a.body)
            );
            let cli = cli_analyze(&args, "tests/fixtures/markers/");
            assert_eq!(a.json(), cli, "{copies} C3D plate file(s)");
        }
        // A C3D trial's own plates: lift.c3d has none, and says so as the CLI does.
        let a = upload(
            &app,
            "format=c3d&name=lift.c3d&mass_kg=75&box_weight_n=100&plate=trial",
            fixture("lift.c3d"),
        )
        .await;
        assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY);
        assert!(a.error().starts_with("lift.c3d"), "{}", a.error());
        assert!(a.error().contains("FORCE_PLATFORM"), "{}", a.error());
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_dynlift"))
            .args(["analyze", "tests/fixtures/markers/lift.c3d", "--mass", "75"])
            .args([
                "--box-weight",
                "100",
                "--plates",
                "tests/fixtures/markers/lift.c3d",
            ])
            .output()
            .unwrap();
        assert_eq!(out.status.code(), Some(2));
        let said = String::from_utf8_lossy(&out.stderr).replace("tests/fixtures/markers/", "");
        assert!(
            said.contains(&a.error()),
            "CLI: {said}\nserver: {}",
            a.error()
        );
    });
}

#[test]
fn bad_uploads_get_4xx_naming_what_is_wrong() {
    rt().block_on(async {
        let app = router(ServeConfig {
            max_upload_bytes: 64 * 1024,
            ..ServeConfig::default()
        });
        let trc = fixture("lift.trc");
        let q = "format=trc&mass_kg=75&box_weight_n=100";
        for (query, body, status, says) in [
            (
                "mass_kg=75&box_weight_n=100",
                trc.clone(),
                422,
                "format: missing",
            ),
            (
                "format=xyz&mass_kg=75&box_weight_n=100",
                trc.clone(),
                422,
                "format",
            ),
            (
                "format=trc&box_weight_n=100",
                trc.clone(),
                422,
                "mass_kg: missing",
            ),
            (
                "format=trc&mass_kg=10&box_weight_n=100",
                trc.clone(),
                422,
                "mass_kg",
            ),
            (
                "format=trc&mass_kg=abc&box_weight_n=100",
                trc.clone(),
                422,
                "mass_kg",
            ),
            (
                "format=trc&mass_kg=75&box_weight_n=-5",
                trc.clone(),
                422,
                "box_weight_n",
            ),
            (
                &format!("{q}&strength=/etc/passwd"),
                trc.clone(),
                422,
                "not a built-in",
            ),
            (
                &format!("{q}&path=/etc/passwd"),
                trc.clone(),
                422,
                "unknown option",
            ),
            (&format!("{q}&stature_m=%ZZ"), trc.clone(), 422, "%-escape"),
            // A repeated option would silently replace the first value.
            (
                &format!("{q}&mass_kg=80"),
                trc.clone(),
                422,
                "mass_kg: given more than once",
            ),
            (q, vec![], 422, "empty"),
            (q, b"not a trc file at all\n1\t2\n".to_vec(), 422, ""),
            (
                "format=c3d&mass_kg=75&box_weight_n=100",
                trc[..500].to_vec(),
                422,
                "",
            ),
            (q, vec![b'x'; 100 * 1024], 413, "65536 bytes"),
            (&format!("{q}&plate=trial"), trc.clone(), 422, "only a C3D"),
            (&format!("{q}&plate=abc"), trc.clone(), 422, "BYTES:NAME"),
            (
                &format!("{q}&plate=0:p.csv"),
                trc.clone(),
                422,
                "BYTES:NAME",
            ),
            (&format!("{q}&plate=12:"), trc.clone(), 422, "BYTES:NAME"),
            (
                &format!("{q}&plate=99999999:p.csv"),
                trc.clone(),
                422,
                "leave no trial",
            ),
            (
                &format!("{q}&plate=18446744073709551615:a.csv&plate=2:b.csv"),
                trc.clone(),
                422,
                "leave no trial",
            ),
            (
                &format!("{q}&plate=10:p.csv"),
                [trc.clone(), b"not,plates".to_vec()].concat(),
                422,
                "p.csv",
            ),
        ] {
            let a = upload(&app, query, body).await;
            assert_eq!(
                a.status.as_u16(),
                status,
                "{query}: {}",
                String::from_utf8_lossy(&a.body)
            );
            assert!(a.error().contains(says), "{query}: {}", a.error());
            assert_security_headers(&a);
        }
        // The default upload limit is 32 MiB; the JSON endpoints keep their own 256 KiB.
        let a = upload(&app_default(), q, vec![b' '; 33 * 1024 * 1024]).await;
        assert_eq!(a.status, StatusCode::PAYLOAD_TOO_LARGE);
    });
}

#[test]
fn a_superseded_request_is_refused_before_its_search_and_the_latest_is_answered() {
    rt().block_on(async {
        let app = app();
        let task = capped(example_task());
        let body = json!({ "task": task, "per_joint": false });
        let a = post_ticket(&app, "/api/percentile", &body, "page-a", 5).await;
        assert_eq!(a.status, StatusCode::OK);
        assert_eq!(a.headers["x-dynlift-cache"], "miss");
        // An older request of the same page: refused, nothing computed.
        let mut older = task.clone();
        older.box_.weight_n += 10.0;
        let stale = json!({ "task": older, "per_joint": false });
        let a = post_ticket(&app, "/api/percentile", &stale, "page-a", 4).await;
        assert_eq!(a.status, StatusCode::CONFLICT);
        assert!(a.error().starts_with("superseded"), "{}", a.error());
        // It was not computed: asked again without a ticket, it is a cache miss.
        let a = post(&app, "/api/percentile", &stale).await;
        assert_eq!(a.status, StatusCode::OK);
        assert_eq!(a.headers["x-dynlift-cache"], "miss");
        // The same number (the page's other questions for the same inputs) is answered, and
        // another page is independent.
        let a = post_ticket(&app, "/api/niosh", &json!({ "task": task }), "page-a", 5).await;
        assert_eq!(a.status, StatusCode::OK);
        let a = post_ticket(&app, "/api/percentile", &stale, "page-b", 1).await;
        assert_eq!(a.status, StatusCode::OK);
        assert_eq!(a.headers["x-dynlift-cache"], "hit");
    });
}

/// Post `body` to `path` as request 1 of `page`, then after `delay_ms` a NIOSH request of the
/// same page (request 2): the newer one is answered, the running one 409 "superseded".
async fn superseded_by_a_newer_request(
    app: &Router,
    path: &'static str,
    body: Value,
    task: &Task,
    page: &'static str,
    delay_ms: u64,
) {
    let running = {
        let app = app.clone();
        tokio::spawn(async move { post_ticket(&app, path, &body, page, 1).await })
    };
    tokio::time::sleep(std::time::Duration::from_millis(delay_ms)).await;
    let newer = post_ticket(app, "/api/niosh", &json!({ "task": task }), page, 2).await;
    assert_eq!(newer.status, StatusCode::OK);
    let a = running.await.expect("the request's task");
    assert_eq!(
        a.status,
        StatusCode::CONFLICT,
        "{}",
        String::from_utf8_lossy(&a.body)
    );
    assert!(a.error().starts_with("superseded"), "{}", a.error());
}

/// A search already running when a newer request of its page arrives is cancelled (it stops
/// within a solver iteration and frees its slot) and answered 409, never with a stale answer.
#[test]
fn a_running_search_is_cancelled_when_its_page_sends_a_newer_request() {
    rt().block_on(async {
        let app = app();
        let task = capped(example_task());
        // The paper's enumeration with a fine step: many solves, so it is still running when
        // the newer request arrives.
        let slow = json!({ "task": task, "method": "enumerate", "step": 0.02, "per_joint": false });
        superseded_by_a_newer_request(&app, "/api/percentile", slow, &task, "page-c", 150).await;
    });
}

/// The capable shares ask one search per population; a newer request of the page cancels
/// those still running (and those still waiting for a slot): 409, never a stale answer.
#[test]
fn a_running_capable_request_is_cancelled_when_its_page_sends_a_newer_request() {
    rt().block_on(async {
        let app = app();
        let task = capped(example_task());
        // Every population, each with its joints' own shares: six searches on two slots.
        let slow = json!({ "task": task, "all": true, "per_joint": true });
        superseded_by_a_newer_request(&app, "/api/capable", slow, &task, "page-d", 20).await;
    });
}

/// A request whose client goes away (the page aborts its requests when its inputs change; here
/// the request's future is dropped, as the HTTP server drops it when the connection closes)
/// has its search cancelled: the only solve slot comes free long before the search could have
/// ended by itself (an enumeration of 80 000 z values), and the next search is answered.
#[test]
fn a_search_whose_request_is_dropped_is_cancelled_and_frees_its_slot() {
    rt().block_on(async {
        let app = router(ServeConfig {
            max_concurrent_solves: 1,
            max_queued_solves: 0,
            max_solve_time_s: SOLVE_CAP_S,
            ..ServeConfig::default()
        });
        let task = capped(example_task());
        let endless =
            json!({ "task": task, "method": "enumerate", "step": 0.0001, "per_joint": false });
        let running = spawn_post(&app, "/api/percentile", endless);
        // The enumeration takes the only slot (it asks for it at once; this waits for that).
        tokio::time::sleep(std::time::Duration::from_millis(300)).await;
        let quick = json!({ "task": task, "method": "direct", "per_joint": false });
        let a = post(&app, "/api/percentile", &quick).await;
        assert_eq!(a.status, StatusCode::SERVICE_UNAVAILABLE, "{}", a.error());
        assert!(
            !running.is_finished(),
            "the enumeration ended or was refused"
        );
        running.abort();
        assert!(running.await.is_err_and(|e| e.is_cancelled()));
        // The slot comes free (the enumeration would hold it for minutes: its request deadline
        // is 120 s); bounded wait, not a timing assertion.
        let mut other = task.clone();
        other.box_.weight_n += 5.0;
        let next = json!({ "task": other, "method": "direct", "per_joint": false });
        for attempt in 0.. {
            let a = post(&app, "/api/percentile", &next).await;
            if a.status == StatusCode::OK {
                break;
            }
            assert_eq!(a.status, StatusCode::SERVICE_UNAVAILABLE, "{}", a.error());
            assert!(
                attempt < 300,
                "the dropped request's search still holds the slot"
            );
            tokio::time::sleep(std::time::Duration::from_millis(100)).await;
        }
    });
}

#[test]
fn predicts_certified_search_is_cancelled_with_its_request() {
    use dynlift::percentile::Cancel;
    use dynlift::serve::Endpoint;
    let task = capped(example_task());
    // z = −3 is far below this lift's z* (about 0.7): the motion is infeasible and predict
    // runs its certified search, which stops on a cancelled handle; at z = 2 the motion is
    // feasible, there is no search, and the same handle changes nothing.
    let cancelled = Cancel::new();
    cancelled.cancel();
    let low = api::PredictRequest {
        task: task.clone(),
        z: -3.0,
    };
    match low.run_cancellable(&cancelled) {
        Err(dynlift::error::Error::Cancelled) => {}
        other => panic!("the certified search did not stop: {other:?}"),
    }
    let fresh = low.run_cancellable(&Cancel::new()).expect("uncancelled");
    let dynlift::serve::Reply::Json(v) = fresh else {
        panic!("not JSON")
    };
    assert!(
        v["required_z"]["z_star"].as_f64().is_some(),
        "an infeasible predict says the lift's z*: {v}"
    );
    let high = api::PredictRequest { task, z: 2.0 };
    let dynlift::serve::Reply::Json(v) = high.run_cancellable(&cancelled).expect("feasible") else {
        panic!("not JSON")
    };
    assert!(v.get("required_z").is_none(), "{v}");
    // Through the server: a newer request from the same page cancels the running predict
    // (its first solve ends, its search stops at once) and it is answered 409.
    rt().block_on(async {
        let app = app();
        let task = capped(example_task());
        let body = json!({ "task": task, "z": -3.0 });
        superseded_by_a_newer_request(&app, "/api/predict", body, &task, "page-p", 50).await;
    });
}

/// A small deterministic generator for the fuzzed bodies.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> u64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        self.0 >> 33
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

#[test]
fn fuzzed_bodies_get_an_answer_with_a_message_never_a_server_error() {
    let task = serde_json::to_value(example_task()).unwrap();
    let x = vec![0.0; 18];
    let bodies = [
        (
            "/api/percentile",
            json!({ "task": task, "per_joint": false }),
        ),
        ("/api/capable", json!({ "task": task })),
        ("/api/max-weight", json!({ "task": task, "z": 0.0 })),
        ("/api/predict", json!({ "task": task, "z": 0.0 })),
        ("/api/niosh", json!({ "task": task, "coupling": "good" })),
        ("/api/model", json!({ "subject": task["subject"] })),
        ("/api/motion", json!({ "task": task, "z": 0.0, "x": x })),
        ("/api/task-toml", json!({ "task": task })),
        ("/api/report", json!({ "task": task })),
    ];
    let junk: &[&[u8]] = &[
        b"\"",
        b"{",
        b"}",
        b"[",
        b"]",
        b",",
        b":",
        b"-1e999",
        b"1e400",
        b"null",
        b"\\u0000",
        b"\xff",
        b"\"\\ud800\"",
        b"NaN",
        b"99999999999999999999",
    ];
    rt().block_on(async {
        // No solve slot: a body that parses and checks gets 503 instead of a search, so the
        // fuzz stays fast; the light endpoints run in full.
        let app = router(ServeConfig {
            max_concurrent_solves: 0,
            max_concurrent_long_searches: 0,
            ..ServeConfig::default()
        });
        let mut rng = Lcg(16);
        for (path, body) in &bodies {
            let text = serde_json::to_vec(body).unwrap();
            for _ in 0..60 {
                let mut b = text.clone();
                match rng.below(4) {
                    0 => b.truncate(rng.below(b.len())),
                    1 => {
                        let i = rng.below(b.len());
                        b[i] = rng.below(256) as u8;
                    }
                    2 => {
                        let i = rng.below(b.len());
                        let j = junk[rng.below(junk.len())];
                        b.splice(i..i, j.iter().copied());
                    }
                    _ => {
                        // A number replaced by an extreme one.
                        let s = String::from_utf8_lossy(&b).into_owned();
                        let nums: Vec<usize> = s
                            .match_indices(|c: char| c.is_ascii_digit())
                            .map(|(i, _)| i)
                            .collect();
                        if let Some(&i) = nums.get(rng.below(nums.len().max(1))) {
                            let v = ["1e308", "-1e308", "0", "-0.0", "1e-320", "12345678"]
                                [rng.below(6)];
                            b.splice(i..i + 1, v.bytes());
                        }
                    }
                }
                let a = call(&app, Method::POST, path, b.clone()).await;
                let s = a.status.as_u16();
                assert!(
                    s == 200 || s == 400 || s == 422 || s == 503,
                    "{path}: {s} for {}: {}",
                    String::from_utf8_lossy(&b),
                    String::from_utf8_lossy(&a.body)
                );
                if s != 200 {
                    assert!(!a.error().is_empty(), "{path}: empty message");
                }
            }
        }
        // Random bytes as a trial, in every format.
        let app = self::app();
        for format in ["c3d", "trc", "motive-csv"] {
            for k in 0..20 {
                let n = 1 + rng.below(4000);
                let mut b: Vec<u8> = (0..n).map(|_| rng.below(256) as u8).collect();
                if k % 2 == 0 {
                    // Start like a real file, then garbage.
                    let real = fixture(match format {
                        "c3d" => "lift.c3d",
                        "trc" => "lift.trc",
                        _ => "lift_motive.csv",
                    });
                    let cut = rng.below(real.len());
                    b = [&real[..cut], &b[..]].concat();
                }
                let a = upload(
                    &app,
                    &format!("format={format}&mass_kg=75&box_weight_n=100"),
                    b,
                )
                .await;
                let s = a.status.as_u16();
                assert!(
                    s == 200 || s == 422,
                    "{format}: {s}: {}",
                    String::from_utf8_lossy(&a.body)
                );
                if s == 422 {
                    assert!(!a.error().is_empty());
                }
            }
        }
    });
}

#[test]
fn long_searches_have_their_own_cap_and_never_take_the_quick_questions_slots() {
    rt().block_on(async {
        let app = router(ServeConfig {
            max_concurrent_solves: 1,
            max_concurrent_long_searches: 0,
            max_solve_time_s: SOLVE_CAP_S,
            ..ServeConfig::default()
        });
        let task = capped(example_task());
        for (path, body) in [
            ("/api/max-weight", json!({ "task": task, "z": 0.0 })),
            ("/api/report", json!({ "task": task })),
        ] {
            let a = post(&app, path, &body).await;
            assert_eq!(a.status, StatusCode::SERVICE_UNAVAILABLE, "{path}");
            assert!(a.error().contains("long searches"), "{}", a.error());
        }
        let a = upload(
            &app,
            "format=trc&mass_kg=75&box_weight_n=100",
            fixture("lift.trc"),
        )
        .await;
        assert_eq!(a.status, StatusCode::SERVICE_UNAVAILABLE);
        let a = post(
            &app,
            "/api/percentile",
            &json!({ "task": task, "per_joint": false }),
        )
        .await;
        assert_eq!(a.status, StatusCode::OK);
    });
}

#[test]
fn requests_beyond_the_slots_wait_in_a_bounded_queue_instead_of_503() {
    rt().block_on(async {
        // One slot and room for three to wait: four different searches at once are all
        // answered, one after the other, none with 503.
        let app = router(ServeConfig {
            max_concurrent_solves: 1,
            max_queued_solves: 3,
            queue_wait_s: 600.0,
            max_solve_time_s: SOLVE_CAP_S,
            ..ServeConfig::default()
        });
        let base = capped(example_task());
        let jobs: Vec<_> = (0..4)
            .map(|k| {
                let task = end_raised(&base, k);
                spawn_post(
                    &app,
                    "/api/percentile",
                    json!({ "task": task, "per_joint": false }),
                )
            })
            .collect();
        for j in jobs {
            let a = j.await.unwrap();
            assert_eq!(
                a.status,
                StatusCode::OK,
                "{}",
                String::from_utf8_lossy(&a.body)
            );
            assert_eq!(a.headers["x-dynlift-cache"], "miss");
        }
        // No room to wait: beyond the slots, 503 at once (no slot at all, so nothing runs).
        let full = router(ServeConfig {
            max_concurrent_solves: 0,
            max_queued_solves: 3,
            ..ServeConfig::default()
        });
        let a = post(&full, "/api/percentile", &json!({ "task": base })).await;
        assert_eq!(a.status, StatusCode::SERVICE_UNAVAILABLE);
        assert!(a.error().starts_with("busy"), "{}", a.error());
    });
}

#[test]
fn a_request_dropped_while_it_waits_for_a_slot_leaves_the_queue() {
    rt().block_on(async {
        // One slot and room for one to wait. A holds the slot; B waits and its client goes
        // away (its future is dropped mid-wait); C, asked while A still runs, must find the
        // queue's one place free again and be answered, not refused with 503 for good.
        let app = router(ServeConfig {
            max_concurrent_solves: 1,
            max_queued_solves: 1,
            queue_wait_s: 600.0,
            max_solve_time_s: SOLVE_CAP_S,
            ..ServeConfig::default()
        });
        let base = capped(example_task());
        let search = |k: usize, per_joint: bool| {
            let task = end_raised(&base, k);
            spawn_post(
                &app,
                "/api/percentile",
                json!({ "task": task, "per_joint": per_joint }),
            )
        };
        let a = search(0, true);
        tokio::time::sleep(std::time::Duration::from_millis(5)).await;
        let b = search(1, false);
        tokio::time::sleep(std::time::Duration::from_millis(10)).await;
        b.abort();
        assert!(b.await.is_err_and(|e| e.is_cancelled()));
        let c = search(2, false).await.unwrap();
        assert_eq!(c.status, StatusCode::OK, "{}", c.error());
        assert_eq!(a.await.unwrap().status, StatusCode::OK);
    });
}

#[test]
fn identical_requests_in_flight_are_computed_once() {
    rt().block_on(async {
        let app = app();
        let body = json!({ "task": capped(example_task()), "per_joint": false, "step": 0.02 });
        let jobs: Vec<_> = (0..3)
            .map(|_| spawn_post(&app, "/api/percentile", body.clone()))
            .collect();
        let mut answers = Vec::new();
        for j in jobs {
            answers.push(j.await.unwrap());
        }
        let kinds: Vec<String> = answers
            .iter()
            .map(|a| {
                assert_eq!(
                    a.status,
                    StatusCode::OK,
                    "{}",
                    String::from_utf8_lossy(&a.body)
                );
                a.headers["x-dynlift-cache"].to_str().unwrap().to_string()
            })
            .collect();
        // One computed it; the others waited for it (or came after it and found it cached).
        assert_eq!(
            kinds.iter().filter(|k| *k == "miss").count(),
            1,
            "{kinds:?}"
        );
        assert!(kinds
            .iter()
            .all(|k| ["miss", "shared", "hit"].contains(&k.as_str())));
        assert!(answers.iter().all(|a| a.body == answers[0].body));
    });
}

// Findings of session 14's input audit (helper harden).

#[test]
fn an_empty_workforce_gets_422_saying_it_is_empty() {
    // `"workforce": ""` was answered "the fractions sum to -0" (after queueing for a slot).
    let task = serde_json::to_value(example_task()).unwrap();
    rt().block_on(async {
        // No solve slot: refused before any search.
        let app = router(ServeConfig {
            max_concurrent_solves: 0,
            max_concurrent_long_searches: 0,
            ..ServeConfig::default()
        });
        for w in ["", " , "] {
            let a = post(
                &app,
                "/api/capable",
                &json!({ "task": task, "workforce": w }),
            )
            .await;
            assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.error());
            assert!(
                a.error().starts_with(&format!(
                    "request: workforce: {w:?} is empty; give POPULATION=FRACTION"
                )),
                "{}",
                a.error()
            );
        }
    });
}

#[test]
fn an_uploaded_trial_allows_the_box_weights_a_task_allows() {
    // `box_weight_n=1500` was accepted (0–2000 N) where a task allows 0–1000 N.
    rt().block_on(async {
        let app = app();
        let a = upload(
            &app,
            "format=trc&mass_kg=75&box_weight_n=1500",
            fixture("lift.trc"),
        )
        .await;
        assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.error());
        assert!(
            a.error()
                .contains("box_weight_n: 1500 N is outside the allowed range 0–1000 N"),
            "{}",
            a.error()
        );
    });
}

#[test]
fn a_number_beyond_f64_gets_422_naming_the_field() {
    // `"stature_m": 1e400` got 400 ("number out of range"), as if the body were not JSON; a
    // top-level `"x": 1e400` passed the unknown-field check and was answered.
    let task = serde_json::to_value(example_task()).unwrap();
    rt().block_on(async {
        let app = app();
        let text = serde_json::to_string(&json!({ "task": task, "z": 0.0 })).unwrap();
        let weight = format!("\"weight_n\":{}", task["box"]["weight_n"]);
        assert!(text.contains(&weight), "{text}");
        for (path, body, field) in [
            (
                "/api/model",
                r#"{"subject":{"stature_m":1e400,"mass_kg":80}}"#.to_string(),
                "subject.stature_m",
            ),
            (
                "/api/model",
                r#"{"subject":{"stature_m":1.8,"mass_kg":-2E+999}}"#.to_string(),
                "subject.mass_kg",
            ),
            (
                "/api/predict",
                text.replace(&weight, "\"weight_n\":1e400"),
                "task.box.weight_n",
            ),
        ] {
            let a = call(&app, Method::POST, path, body.into_bytes()).await;
            assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.error());
            assert!(
                a.error().starts_with(&format!(
                    "request body: {field}: number out of range at line 1"
                )) && a.error().contains("beyond what a 64-bit float holds"),
                "{}",
                a.error()
            );
        }
        let a = call(
            &app,
            Method::POST,
            "/api/model",
            br#"{"subject":{"stature_m":1.8,"mass_kg":80},"x":1e400}"#.to_vec(),
        )
        .await;
        assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{}", a.error());
        assert!(
            a.error().starts_with("request body: unknown field `x`"),
            "{}",
            a.error()
        );
        // Malformed JSON is still 400.
        let a = call(&app, Method::POST, "/api/model", b"{\"subject\":".to_vec()).await;
        assert_eq!(a.status, StatusCode::BAD_REQUEST, "{}", a.error());
    });
}

/// Every 422 about a request's own options names the request's JSON field (docs/API.md), never
/// the CLI flag that fills it: `/api/niosh` said "--frequency: frequency: 61 lifts/min …",
/// `/api/max-weight` "--max-n", `/api/capable` "--workforce", `/api/percentile` "--z-low". And
/// each is refused before any solve (no slot: a request that passed would get 503). The CLI
/// keeps naming its flags.
#[test]
fn every_option_error_names_the_request_field_not_a_cli_flag() {
    let task = serde_json::to_value(example_task()).unwrap();
    let with = |extra: Value| {
        let mut body = json!({ "task": task });
        for (k, v) in extra.as_object().unwrap() {
            body[k] = v.clone();
        }
        body
    };
    let cases = [
        ("/api/percentile", json!({ "step": 0.0 }), "request: step: "),
        (
            "/api/percentile",
            json!({ "z_low": 9.0 }),
            "request: z_low: ",
        ),
        (
            "/api/percentile",
            json!({ "z_high": -9.0 }),
            "request: z_high: ",
        ),
        (
            "/api/percentile",
            json!({ "z_low": 1.0, "z_high": 0.5 }),
            "request: z_low, z_high: 1 is not below 0.5",
        ),
        (
            "/api/capable",
            json!({ "workforce": "female=0.5,male=0.6" }),
            "request: workforce: the fractions sum to 1.1",
        ),
        (
            "/api/capable",
            json!({ "workforce": "female=x,male=1" }),
            "request: workforce: ",
        ),
        (
            "/api/capable",
            json!({ "workforce": "female=2" }),
            "request: workforce fraction of female: ",
        ),
        (
            "/api/capable",
            json!({ "workforce": "martian=1" }),
            "request: workforce (population): ",
        ),
        (
            "/api/capable",
            json!({ "workforce": "" }),
            "request: workforce: ",
        ),
        ("/api/max-weight", json!({ "z": 9.0 }), "request: z: "),
        (
            "/api/max-weight",
            json!({ "z": 0.0, "max_n": 0.0 }),
            "request: max_n: 0 N is outside the allowed range 1–1000 N",
        ),
        (
            "/api/max-weight",
            json!({ "z": 0.0, "tolerance_n": 0.0 }),
            "request: tolerance_n: ",
        ),
        ("/api/predict", json!({ "z": 9.0 }), "request: z: "),
        (
            "/api/niosh",
            json!({ "frequency_lifts_per_min": 61.0 }),
            "request: frequency_lifts_per_min: 61 lifts/min is outside the allowed range 0–60",
        ),
        (
            "/api/niosh",
            json!({ "work_duration_h": 0.0 }),
            "request: work_duration_h: 0 h is outside (0, 8] h",
        ),
        ("/api/motion", json!({ "z": 9.0, "x": [] }), "request: z: "),
    ];
    rt().block_on(async {
        let app = router(ServeConfig {
            max_concurrent_solves: 0,
            max_concurrent_long_searches: 0,
            ..ServeConfig::default()
        });
        for (path, extra, says) in cases {
            let body = with(extra.clone());
            let a = post(&app, path, &body).await;
            assert_eq!(a.status, StatusCode::UNPROCESSABLE_ENTITY, "{path} {extra}");
            let e = a.error();
            assert!(
                e.starts_with(says),
                "{path} {extra}: {e:?} does not start {says:?}"
            );
            assert!(!e.contains("--"), "{path} {extra}: {e:?} names a CLI flag");
        }
    });
    // The CLI names its flags for the same values.
    let t = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/task.toml");
    let t = t.to_str().unwrap();
    for (args, says) in [
        (
            vec!["niosh", t, "--frequency", "61"],
            "--frequency: frequency: ",
        ),
        (
            vec!["niosh", t, "--duration-h", "0"],
            "--duration-h: work_duration: ",
        ),
        (
            vec!["max-weight", t, "--z", "0", "--max-n", "0"],
            "--max-n: max_n: ",
        ),
        (
            vec!["capable", t, "--workforce", "female=0.5,male=0.6"],
            "--workforce: workforce: ",
        ),
        (
            vec!["percentile", t, "--z-low", "1", "--z-high", "0.5"],
            "--z-low, --z-high: ",
        ),
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_dynlift"))
            .args(&args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(says), "{args:?}: {err}");
    }
}
