//! `cellhost serve`: the operator's web page. One page shows the live wrist camera with the
//! plugin's answers drawn over it, the cell's state, the cell's programs with their check
//! status, Run and Stop, the teach wizard, and the run reports.
//!
//! - [`camera`]: the page's own cell client: frames (PNG) and states for every open page
//! - [`control`]: one operator at a time; the others watch
//! - [`runs`]: a program run on a thread of its own, as `cellhost run` runs it, and Stop
//! - [`files`]: the programs folder (checked) and the workspace's reports
//! - [`socket`]: a page's WebSocket; [`http`]: the routes and the token
//!
//! The page is one HTML file compiled into the binary: nothing comes from the network.

mod camera;
mod control;
mod files;
mod http;
mod runs;
mod socket;

use crate::ctx::RunOptions;
use crate::live::Live;
use anyhow::Context;
use cell_client::Cell;
use cell_config::CellConfig;
use std::net::SocketAddr;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

pub struct ServeArgs {
    pub cell: PathBuf,
    /// The programs the page lists (`*.yaml` with a `program:` key).
    pub programs: PathBuf,
    pub skills: Vec<PathBuf>,
    /// Demos, models and reports of every run started from the page (None: the one the
    /// programs name).
    pub workspace: Option<PathBuf>,
    pub connect: Vec<String>,
    pub listen: SocketAddr,
    /// Required when `listen` is not a loopback address.
    pub token: Option<String>,
    pub plugins: Option<PathBuf>,
    pub options: RunOptions,
}

/// What every page and run of the server shares.
pub(crate) struct Hub {
    pub args: ServeArgs,
    pub config: CellConfig,
    pub workspace: PathBuf,
    pub cell: Arc<Cell>,
    pub live: Arc<Live>,
    pub control: control::Control,
    pub runs: runs::Runs,
    pub camera: camera::Feeds,
    /// Ctrl-C: the pages' sockets close, the server ends.
    pub shutdown: Arc<AtomicBool>,
}

pub fn serve(args: ServeArgs) -> anyhow::Result<()> {
    anyhow::ensure!(
        args.listen.ip().is_loopback() || args.token.as_ref().is_some_and(|t| t.len() >= 16),
        "listening on {} lets other machines drive the arm: give --token with at least 16 characters (pages then open /?token=...)",
        args.listen
    );
    let config = CellConfig::load(&args.cell)?;
    let workspace = match &args.workspace {
        Some(w) => crate::run::tidy(w),
        None => files::programs_workspace(&args.programs)?,
    };
    let endpoints = crate::run::endpoints(&config, &args.connect, false);
    let mut cell = Cell::connect(&config, &endpoints)?;
    let stop = crate::run::interrupt_flag()?;
    cell.interrupt_on(stop.clone());
    cell.wait_alive(Duration::from_secs(10))
        .with_context(|| format!("no cell {} at {:?}", config.id, endpoints.connect))?;
    let hub = Arc::new(Hub {
        camera: camera::Feeds::new(),
        args,
        config,
        workspace,
        cell: Arc::new(cell),
        live: Arc::new(Live::new()),
        control: control::Control::default(),
        runs: runs::Runs::default(),
        shutdown: stop.clone(),
    });
    camera::start(hub.clone());
    warm_plugins(&hub);
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?;
    runtime.block_on(async {
        let listener = tokio::net::TcpListener::bind(hub.args.listen)
            .await
            .with_context(|| format!("cannot listen on {}", hub.args.listen))?;
        let at = listener.local_addr()?;
        // The line a supervisor (or a test) waits for.
        println!(
            "serving http://{at}/ (cell {}, workspace {})",
            hub.config.id,
            hub.workspace.display()
        );
        let app = http::router(hub.clone());
        axum::serve(listener, app.into_make_service_with_connect_info::<SocketAddr>())
            .with_graceful_shutdown(ctrl_c(stop.clone()))
            .await
            .context("the web server failed")
    })?;
    hub.runs.stop(&hub);
    hub.runs.wait();
    Ok(())
}

/// Compiles the installed plugins that no install compiled (the folder's cache or the
/// workspace's) while the operator teaches and trains: the wizard's first pick would
/// otherwise wait for the compiler (18 s on two cores).
fn warm_plugins(hub: &Hub) {
    let folder = hub
        .args
        .plugins
        .clone()
        .or_else(|| hub.config.plugins.dir.clone())
        .unwrap_or_else(|| hub.args.options.plugins_dir.clone());
    let wasm: Vec<PathBuf> = plugin_folder::Folder::new(&folder)
        .list()
        .into_iter()
        .flatten()
        .map(|i| i.wasm())
        .collect();
    let (workspace, compiler) = (hub.workspace.clone(), hub.args.options.compiler.clone());
    std::thread::spawn(move || {
        let Ok(runtime) = crate::ctx::plugin_runtime(&workspace, &folder, compiler) else {
            return;
        };
        for w in wasm {
            // A plugin that does not load says so when a program uses it.
            let _ = runtime.load(&w);
        }
    });
}

/// Resolves once Ctrl-C set `stop`.
async fn ctrl_c(stop: Arc<AtomicBool>) {
    while !stop.load(std::sync::atomic::Ordering::SeqCst) {
        tokio::time::sleep(Duration::from_millis(100)).await;
    }
}
