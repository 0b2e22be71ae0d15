//! What every primitive works with: the cell, its configuration, the workspace, the report,
//! and how long to wait for the cell.

use crate::report::Report;
use cell_client::Cell;
use cell_config::CellConfig;
use cell_protocol::Twist;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// How long a move, a gripper command or a query may take before the cell counts as stuck.
pub const T: Duration = Duration::from_secs(60);

/// A realtime cell's frames further apart than this (wall clock) mean the camera or the cell
/// stalled.
pub const STALE: Duration = Duration::from_millis(200);

/// A lockstep cell renders each frame in answer to a command and takes what time its machine
/// needs (a loaded 2-core machine rendering in software: a few hundred ms at worst); only a
/// frame this late means it stalled.
pub const STALE_LOCKSTEP: Duration = Duration::from_secs(3);

/// Settings of a run that are not in the program.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The plugin folder (plugin_folder): its installed plugins are what servo steps name.
    pub plugins_dir: PathBuf,
    /// Train for this many iterations instead of the recipe's (quick runs, tests).
    pub train_iterations: Option<usize>,
    /// A program that compiles plugins into the cache when it is cold (`cellhost
    /// compile-plugin`; plugin_runtime::Runtime::compile_elsewhere); None: in this process.
    pub compiler: Option<(PathBuf, Vec<std::ffi::OsString>)>,
}

/// The plugin runtime of a workspace: compiled code from the plugin folder's cache (what
/// `cellhost plugin install` wrote, shared by every workspace), else the workspace's own; a
/// cold component compiled by `compiler` where given.
pub fn plugin_runtime(
    workspace: &Path,
    plugins_dir: &Path,
    compiler: Option<(PathBuf, Vec<std::ffi::OsString>)>,
) -> anyhow::Result<plugin_runtime::Runtime> {
    let mut runtime = plugin_runtime::Runtime::new(Some(workspace.join("cache").join("plugins")))?
        .with_shared_cache(plugin_folder::Folder::new(plugins_dir).compiled_dir());
    if let Some((program, args)) = compiler {
        runtime = runtime.compile_elsewhere(program, args);
    }
    Ok(runtime)
}

pub struct Ctx {
    pub cell: Cell,
    pub config: CellConfig,
    pub workspace: PathBuf,
    /// Shared with the plugin runtime's log sink: a plugin's lines are the run's lines too.
    pub report: Arc<Report>,
    pub options: RunOptions,
    /// Set by Ctrl-C.
    pub stop: Arc<AtomicBool>,
    runtime: Option<Arc<plugin_runtime::Runtime>>,
    /// Plugins being compiled ahead of the servo steps that use them.
    warming: Option<std::thread::JoinHandle<()>>,
}

impl Ctx {
    pub fn new(
        cell: Cell,
        config: CellConfig,
        workspace: PathBuf,
        report: Report,
        options: RunOptions,
        stop: Arc<AtomicBool>,
    ) -> Self {
        Self {
            cell,
            config,
            workspace,
            report: Arc::new(report),
            options,
            stop,
            runtime: None,
            warming: None,
        }
    }

    pub fn demo_dir(&self, object: &str) -> PathBuf {
        self.workspace.join("demos").join(object)
    }

    pub fn models_dir(&self) -> PathBuf {
        self.workspace.join("models")
    }

    /// The plugin runtime, made on first use (compiled components are cached in the workspace).
    pub fn runtime(&mut self) -> anyhow::Result<Arc<plugin_runtime::Runtime>> {
        if self.runtime.is_none() {
            let mut runtime = plugin_runtime(
                &self.workspace,
                &self.options.plugins_dir,
                self.options.compiler.clone(),
            )?;
            let report = self.report.clone();
            runtime = runtime.log_to(Arc::new(move |plugin, level, message| {
                report.log(format!(
                    "  {plugin} ({}): {message}",
                    plugin_runtime::level_name(level)
                ))
            }));
            self.runtime = Some(Arc::new(runtime));
        }
        Ok(self.runtime.clone().expect("made above"))
    }

    /// The installed plugin of that name (`vision-grasp`): its manifest and component.
    pub fn plugin(&self, plugin: &str) -> Result<plugin_folder::Installed, plugin_folder::FolderError> {
        plugin_folder::Folder::new(&self.options.plugins_dir).find(plugin)
    }

    /// Compiles `plugins` into the runtime's disk cache on a thread of its own while the
    /// program's first steps run (a new workspace's first pick would otherwise wait for the
    /// compiler: 17 s for vision-grasp on two cores). Errors are left to the servo's own load.
    pub fn warm_plugins(&mut self, plugins: impl IntoIterator<Item = String>) -> anyhow::Result<()> {
        let paths: Vec<PathBuf> = plugins
            .into_iter()
            .filter_map(|p| self.plugin(&p).ok())
            .map(|i| i.wasm())
            .collect();
        if paths.is_empty() {
            return Ok(());
        }
        let runtime = self.runtime()?;
        self.warming = Some(std::thread::spawn(move || {
            for p in paths {
                let _ = runtime.load(&p);
            }
        }));
        Ok(())
    }

    /// Waits for [`Ctx::warm_plugins`]: its compile is further along than a new one would be.
    pub fn warmed(&mut self) {
        if let Some(h) = self.warming.take() {
            let _ = h.join();
        }
    }

    /// Stops the arm: a zero twist (it also preempts a move in progress).
    pub fn halt(&self) {
        let _ = self.cell.twist(&Twist::zero());
    }

    /// A state taken after this call. The zero twist first is a command: a lockstep cell
    /// advances one frame for it (and publishes states); a realtime one holds still. In a
    /// lockstep simulator the clock's answer names the state: the first after it (the frame's
    /// states come within a millisecond, and which one a reader got first depended on when
    /// its thread ran).
    pub fn state_now(&self) -> anyhow::Result<cell_protocol::State> {
        // The old states dropped first: a lockstep cell answers the command with its next
        // states within a millisecond, before a drop after it would run.
        self.cell.skip_states();
        self.halt();
        if let Some(t) = self.lockstep_sim_time()? {
            return Ok(self.cell.state_after(t, T)?);
        }
        Ok(self.cell.state(T)?)
    }

    /// In a lockstep simulator, its time now, by a clock query (a command: the cell then
    /// advances a frame); else None.
    fn lockstep_sim_time(&self) -> anyhow::Result<Option<u64>> {
        if self.config.sim.is_none() {
            return Ok(None);
        }
        let clock = self.cell.sim_clock(cell_protocol::ClockRequest::query(), T)?;
        Ok((clock.mode == cell_protocol::ClockMode::Lockstep).then_some(clock.sim_time_ns))
    }

    /// A frame taken after this call (within `timeout`), from where the arm stands: the arm
    /// stopped first (a command, for which a lockstep cell renders its next frame). A lockstep
    /// simulator's clock then names the frame to take: a camera watch begun just before has
    /// the frame of now sent at once, and whether that came before the old frames were
    /// dropped decided which frame was taken, so two runs of one episode differed.
    pub fn frame_now(&self, timeout: Duration) -> anyhow::Result<cell_client::Frame> {
        let _watch = self.cell.watch_camera()?;
        self.cell.skip_frames();
        self.halt();
        if let Some(t) = self.lockstep_sim_time()? {
            return Ok(self.cell.next_frame_after(t, timeout)?);
        }
        Ok(self.cell.next_frame(timeout)?)
    }

    /// The cell is a simulator only if it answers the simulator's keys; a real cell does not.
    pub fn require_sim(&self, what: &str) -> anyhow::Result<()> {
        anyhow::ensure!(
            self.config.sim.is_some(),
            "{what} runs only against a simulated cell; {} has no `sim` section",
            self.config.source.display()
        );
        self.cell.sim_truth(Duration::from_secs(5)).map_err(|e| {
            anyhow::anyhow!("{what} runs only against a simulator, and the cell did not answer as one: {e}")
        })?;
        Ok(())
    }
}
