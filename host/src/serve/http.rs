//! The routes: the page, its WebSocket, the programs and reports as JSON, a report's files.
//! With a token (`--token`, required off loopback) every request must carry it, as the
//! `token` query parameter (the page passes on the one it was opened with).

use super::{Hub, files, socket};
use axum::extract::{ConnectInfo, Path, Query, Request, State, WebSocketUpgrade};
use axum::http::{StatusCode, header};
use axum::middleware::{self, Next};
use axum::response::{Html, IntoResponse, Response};
use axum::routing::get;
use axum::{Json, Router};
use std::collections::HashMap;
use std::net::SocketAddr;
use std::sync::Arc;

const PAGE: &str = include_str!("page.html");

type Shared = State<Arc<Hub>>;

pub(crate) fn router(hub: Arc<Hub>) -> Router {
    Router::new()
        .route("/", get(|| async { Html(PAGE) }))
        .route("/ws", get(ws))
        .route("/api/programs", get(programs))
        .route("/api/reports", get(reports))
        .route("/api/demos", get(demos))
        .route("/files/{report}/{*path}", get(report_file))
        .layer(middleware::from_fn_with_state(hub.clone(), token))
        .with_state(hub)
}

async fn token(State(hub): Shared, req: Request, next: Next) -> Response {
    let Some(want) = &hub.args.token else {
        return next.run(req).await;
    };
    let given = req
        .uri()
        .query()
        .into_iter()
        .flat_map(|q| q.split('&'))
        .find_map(|kv| kv.strip_prefix("token="));
    // Compared in constant time: a guess must not learn a prefix from the timing.
    let same = given.is_some_and(|g| {
        g.len() == want.len() && g.bytes().zip(want.bytes()).fold(0u8, |a, (x, y)| a | (x ^ y)) == 0
    });
    match same {
        true => next.run(req).await,
        false => (
            StatusCode::UNAUTHORIZED,
            "this cell's page needs its token: open /?token=...",
        )
            .into_response(),
    }
}

async fn ws(
    State(hub): Shared,
    ConnectInfo(from): ConnectInfo<SocketAddr>,
    Query(q): Query<HashMap<String, String>>,
    upgrade: WebSocketUpgrade,
) -> Response {
    // The name the operator typed on the page, if any, and where the page is.
    let name: String = q
        .get("name")
        .map(|n| n.chars().filter(|c| !c.is_control()).take(40).collect())
        .unwrap_or_default();
    let label = match name.trim() {
        "" => format!("a page at {from}"),
        n => format!("{n} (at {from})"),
    };
    // `frames=0`: a client that wants the events but not the camera (a status display, a
    // script driving the cell) costs no frames.
    let frames = q.get("frames").is_none_or(|f| f != "0");
    upgrade.on_upgrade(move |s| socket::run(s, hub, label, frames))
}

async fn programs(State(hub): Shared) -> Response {
    match tokio::task::spawn_blocking(move || files::programs(&hub)).await {
        Ok(p) => Json(p).into_response(),
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, e.to_string()).into_response(),
    }
}

async fn reports(State(hub): Shared) -> Response {
    match tokio::task::spawn_blocking(move || files::reports(&hub, 50)).await {
        Ok(r) => Json(r).into_response(),
        Err(e) => (StatusCode::INTERNAL_SERVER_ERROR, e.to_string()).into_response(),
    }
}

/// The objects the workspace has demonstrations of.
async fn demos(State(hub): Shared) -> Response {
    let dir = hub.workspace.join("demos");
    let mut taught: Vec<String> = std::fs::read_dir(&dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter(|e| e.path().join("demo.yaml").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    taught.sort();
    Json(taught).into_response()
}

async fn report_file(State(hub): Shared, Path((report, path)): Path<(String, String)>) -> Response {
    let Some(file) = files::report_file(&hub, &report, &path) else {
        return (StatusCode::NOT_FOUND, "no such report file").into_response();
    };
    let kind = match file.extension().and_then(|e| e.to_str()) {
        Some("png") => "image/png",
        Some("json") => "application/json",
        Some("mcap") => "application/octet-stream",
        _ => "text/plain; charset=utf-8",
    };
    match tokio::fs::read(&file).await {
        Ok(bytes) => ([(header::CONTENT_TYPE, kind)], bytes).into_response(),
        Err(e) => (StatusCode::NOT_FOUND, e.to_string()).into_response(),
    }
}
