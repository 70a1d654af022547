//! The `hecs-scene` command-line tool.
//!
//! `hecs-scene` with no arguments runs [`demo`]: the standard `humanoids`
//! scene (4,000 rigs of 68 joints, a box on every joint, spread out as the
//! crowd) plays the shared `animated` clip for 180 frames while a camera
//! moving over the crowd culls it; the per-phase timings (advance, sample,
//! propagate, track, bounds, cull) and the visible object count are printed
//! and a picture of what the camera sees in the last frame is written.
//!
//! The other commands:
//!
//! - `sample FILE [--animation A] [--times T,..]`: every node's local and
//!   world transform, world box and objects (name, visible, world box) at
//!   each time, as JSON; each time is evaluated from the file's state as
//!   loaded (propagate → auto-track → bounds), so their order never matters.
//! - `query FILE (--box B | --sphere S | --ray R | --camera E --target T)
//!   [--time T] [--animation A] [--mask M] [--visible-only]`: the objects the
//!   shape reaches (docs/SEMANTICS.md §7 order; rays nearest first, with the
//!   distance), as JSON.
//! - `convert IN OUT.json`: any file as a scene file.
//! - `inspect FILE [--dot]`: the hierarchy with local transforms, objects,
//!   world boxes and tracking, and the clips; or a Graphviz digraph.
//! - `plot FILE --animation A --node N --out F`: a node's channels over a
//!   clip; `plot FILE --scene --out F`: the scene from the front and the top.
//! - `bench`: the standard scenes and workloads, timed.
//!
//! Exit status: 0 on success, 2 on bad usage, 1 on bad input (with one line
//! on stderr naming the file and the problem).

/// `println!` that stops the command instead of panicking when standard
/// output cannot be written: `outln!(...)?`-style, it returns from the
/// enclosing function with [`Failure::Closed`] when the reader has gone
/// (`hecs-scene inspect big.json | head`), or [`Failure::Input`] for any
/// other write error.
macro_rules! outln {
    () => {
        $crate::write_line(format_args!(""))?
    };
    ($($arg:tt)*) => {
        $crate::write_line(format_args!($($arg)*))?
    };
}

mod bench;
mod convert;
mod demo;
mod draw;
mod inspect;
mod load;
mod plot;
mod pose;
mod query;
mod sample;

use clap::{Parser, Subcommand};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

/// Scene graph, node animation and scene queries for hecs: demo, sample, query, convert, inspect,
/// plot, bench.
#[derive(Debug, Parser)]
#[command(
    name = "hecs-scene",
    version,
    about = "Scene graph, node animation and scene queries for hecs: demo, sample, query, convert, inspect, plot, bench"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// Let glTF files read external buffers from this folder and below
    /// (default: each glTF file's own folder; `..` and links out of it are refused)
    #[arg(long, global = true, value_name = "DIR")]
    allow_root: Option<PathBuf>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Animate and cull the humanoids crowd, print per-phase timings, draw what the camera sees (the default).
    Demo {
        /// Number of 68-joint rigs.
        #[arg(long, default_value_t = 4000)]
        rigs: usize,
        /// Frames to run at 60 Hz.
        #[arg(long, default_value_t = demo::DEFAULT_FRAMES)]
        frames: usize,
        /// Worker threads sampling and propagation split their work over (default: one per core, at most 256).
        #[arg(long, default_value_t = default_threads())]
        threads: usize,
        /// Where to write the picture of the last frame (PNG).
        #[arg(long, default_value = "hecs-scene-demo.png")]
        out: PathBuf,
        /// Also write the run as an animated GIF (the top view of the crowd and the camera, every few frames).
        #[arg(long, value_name = "FILE")]
        gif: Option<PathBuf>,
    },
    /// Evaluate a scene file (.json) or glTF file (.gltf, .glb) at clip times; print JSON.
    ///
    /// Each node: local and world transform, world box (or null) and objects (name, visible,
    /// world box). Each time is evaluated from the file as loaded: propagate, auto-track, bounds.
    Sample {
        /// The scene or glTF file.
        file: PathBuf,
        /// The clip to play, by name or index (without it: the rest pose).
        #[arg(long)]
        animation: Option<String>,
        /// Comma-separated clip times, each given to the playback's set_time.
        #[arg(
            long,
            value_delimiter = ',',
            allow_negative_numbers = true,
            default_value = "0"
        )]
        times: Vec<f32>,
        /// The clip state's blend weight.
        #[arg(long, default_value_t = 1.0, allow_negative_numbers = true)]
        weight: f32,
        /// Clamp times to the clip instead of looping.
        #[arg(long)]
        no_loop: bool,
    },
    /// Write a scene file (.json) or glTF file (.gltf, .glb) as a scene file (.json).
    Convert {
        /// The scene or glTF file to read.
        input: PathBuf,
        /// The scene file to write (.json).
        output: PathBuf,
    },
    /// Find the objects a box, sphere, ray or camera reaches at a clip time; print JSON.
    ///
    /// The scene is brought to --time (with --animation, played as `sample` plays it), then
    /// propagated, auto-tracked and bounded. Prints {"hits": [{"object", "node"}]} in
    /// depth-first order (rays: with "distance", nearest first).
    Query {
        /// The scene or glTF file.
        file: PathBuf,
        /// The clip time the scene is brought to.
        #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
        time: f32,
        /// The clip to play, by name or index (without it: the rest pose).
        #[arg(long)]
        animation: Option<String>,
        /// Keep only objects whose query mask shares a bit with M (decimal or 0x hex; every
        /// shape, the camera too).
        #[arg(long, value_name = "M")]
        mask: Option<String>,
        /// Keep only visible objects (the camera always does).
        #[arg(long)]
        visible_only: bool,
        /// Objects whose world box intersects this box (touching counts).
        #[arg(
            long = "box",
            value_name = "x0,y0,z0,x1,y1,z1",
            allow_hyphen_values = true
        )]
        boxed: Option<String>,
        /// Objects whose world box comes within r of the centre.
        #[arg(long, value_name = "x,y,z,r", allow_hyphen_values = true)]
        sphere: Option<String>,
        /// Objects whose world box the ray enters, nearest first, with the distance along the
        /// normalised direction.
        #[arg(long, value_name = "ox,oy,oz,dx,dy,dz", allow_hyphen_values = true)]
        ray: Option<String>,
        /// The render list of a camera at this eye position, looking at --target
        /// (right-handed view, 0..1-depth perspective).
        #[arg(long, value_name = "ex,ey,ez", allow_hyphen_values = true)]
        camera: Option<String>,
        /// The point the camera looks at.
        #[arg(
            long,
            value_name = "x,y,z",
            allow_hyphen_values = true,
            requires = "camera"
        )]
        target: Option<String>,
        /// The camera's up direction (default 0,1,0).
        #[arg(
            long,
            value_name = "x,y,z",
            allow_hyphen_values = true,
            requires = "camera"
        )]
        up: Option<String>,
        /// Vertical field of view, degrees.
        #[arg(
            long,
            value_name = "DEG",
            default_value_t = 60.0,
            allow_negative_numbers = true,
            requires = "camera"
        )]
        fov_y: f32,
        /// Width over height.
        #[arg(
            long,
            default_value_t = 1.0,
            allow_negative_numbers = true,
            requires = "camera"
        )]
        aspect: f32,
        /// Near plane distance.
        #[arg(
            long,
            default_value_t = 0.1,
            allow_negative_numbers = true,
            requires = "camera"
        )]
        near: f32,
        /// Far plane distance.
        #[arg(
            long,
            default_value_t = 1000.0,
            allow_negative_numbers = true,
            requires = "camera"
        )]
        far: f32,
    },
    /// Print the hierarchy with local transforms, objects, world boxes and tracking, and every clip.
    Inspect {
        /// The scene or glTF file.
        file: PathBuf,
        /// Print the hierarchy as a Graphviz digraph instead (objects as boxes, tracking as
        /// dashed edges).
        #[arg(long)]
        dot: bool,
    },
    /// Plot a node's channels over a clip, keyframes marked; or, with --scene, the scene from
    /// the front and from the top (PNG or SVG).
    Plot {
        /// The scene or glTF file.
        file: PathBuf,
        /// The clip, by name or index (with --scene: the clip to pose the scene with).
        #[arg(long, required_unless_present = "scene")]
        animation: Option<String>,
        /// The node, by name or index.
        #[arg(long, required_unless_present = "scene", conflicts_with = "scene")]
        node: Option<String>,
        /// Draw the scene instead: nodes, bones and object boxes, front (x/y) and top (x/z).
        #[arg(long)]
        scene: bool,
        /// With --scene: the clip time the scene is posed at (default 0).
        #[arg(long, allow_negative_numbers = true)]
        time: Option<f32>,
        /// The picture to write: FILE.png or FILE.svg.
        #[arg(long)]
        out: PathBuf,
        /// With --scene and --animation: also write the scene over the clip as an animated GIF.
        #[arg(long, value_name = "FILE", requires = "scene")]
        gif: Option<PathBuf>,
    },
    /// Time a standard scene and workload.
    Bench {
        /// forest, humanoids, wide, chain or random.
        #[arg(long)]
        scene: String,
        /// dynamic, sparse, static, reparent; or, on humanoids only: animated, bounds,
        /// bounds-sparse, bounds-static (the bounds pass of the crowd), cull (its render-list query).
        #[arg(long)]
        workload: String,
        /// Worker threads sampling and propagation split their work over (1 by default, so
        /// figures compare across machines).
        #[arg(long, default_value_t = 1)]
        threads: usize,
        /// Measured frames (after 5 warm-up frames).
        #[arg(long, default_value_t = 100)]
        frames: usize,
        /// With `--scene random`: its generator at this many nodes (1,000 to
        /// 16,000,000) instead of 1,000,000, to see how the cost per node
        /// scales.
        #[arg(long)]
        nodes: Option<u32>,
        /// Propagate in tracked mode (`TransformCache::track_changes`):
        /// the workload's plain writes are marked, and the marks are timed
        /// with the frame. Propagation workloads only.
        #[arg(long)]
        tracked: bool,
        /// Print one JSON line.
        #[arg(long)]
        json: bool,
    },
}

/// The most frames `demo` and `bench` run.
pub(crate) const MAX_FRAMES: usize = 1_000_000;

/// Why a command failed, and with which exit status.
#[derive(Debug)]
pub(crate) enum Failure {
    /// Bad usage: exit 2.
    Usage(String),
    /// Bad input (a file, a name): exit 1.
    Input(String),
    /// Standard output was closed by its reader (a pipe into `head`): stop
    /// quietly with status 0, as Unix tools do.
    Closed,
}

/// Writes `value` as pretty JSON and a newline to standard output,
/// streamed rather than built as one string first (the sample of a
/// million-node file is over a gigabyte of text), with `outln!`'s rule for
/// a closed pipe. `file` names the input in the (unexpected) error of a
/// value JSON cannot hold.
pub(crate) fn write_json(value: &impl serde::Serialize, file: &Path) -> Result<(), Failure> {
    use std::io::Write;
    let mut out = std::io::BufWriter::with_capacity(1 << 16, std::io::stdout().lock());
    serde_json::to_writer_pretty(&mut out, value).map_err(|e| match e.io_error_kind() {
        Some(kind) => stdout_failure(kind.into()),
        None => Failure::input(format!("{}: {e}", file.display())),
    })?;
    out.write_all(b"\n").map_err(stdout_failure)?;
    out.flush().map_err(stdout_failure)
}

/// Writes one line to standard output (see `outln!`).
pub(crate) fn write_line(line: std::fmt::Arguments<'_>) -> Result<(), Failure> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    out.write_fmt(line)
        .and_then(|()| out.write_all(b"\n"))
        .map_err(stdout_failure)
}

/// What a failed write to standard output means: a reader that has gone
/// ([`Failure::Closed`]), or an error to report.
fn stdout_failure(e: std::io::Error) -> Failure {
    match e.kind() {
        std::io::ErrorKind::BrokenPipe => Failure::Closed,
        _ => Failure::input(format!("cannot write to standard output: {e}")),
    }
}

impl Failure {
    pub(crate) fn usage(msg: impl Into<String>) -> Self {
        Self::Usage(msg.into())
    }
    pub(crate) fn input(msg: impl Into<String>) -> Self {
        Self::Input(msg.into())
    }
}

/// One thread per core (1 if that cannot be told), at most
/// [`MAX_THREADS`].
fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| usize::from(n).min(MAX_THREADS))
}

/// The most worker threads `demo` and `bench` take.
pub(crate) const MAX_THREADS: usize = 256;

/// Runs `job` on a rayon pool of `threads` threads: the systems split
/// their work over it (one thread: everything runs sequentially).
fn with_threads(
    threads: usize,
    job: impl FnOnce() -> Result<(), Failure> + Send,
) -> Result<(), Failure> {
    if !(1..=MAX_THREADS).contains(&threads) {
        return Err(Failure::usage(format!(
            "--threads {threads}: must be between 1 and {MAX_THREADS}"
        )));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .thread_name(|i| format!("hecs-scene-worker-{i}"))
        .build()
        .map_err(|e| Failure::input(format!("cannot start {threads} worker threads: {e}")))?;
    pool.install(job)
}

fn main() -> ExitCode {
    let cli = match Cli::try_parse() {
        Ok(cli) => cli,
        Err(e) => {
            // Help and version go to stdout with status 0; usage errors exit 2.
            let _ = e.print();
            return if e.use_stderr() {
                ExitCode::from(2)
            } else {
                ExitCode::SUCCESS
            };
        }
    };
    load::allow_root(cli.allow_root);
    let result = match cli.command.unwrap_or(Command::Demo {
        rigs: 4000,
        frames: demo::DEFAULT_FRAMES,
        threads: default_threads(),
        out: PathBuf::from("hecs-scene-demo.png"),
        gif: None,
    }) {
        Command::Demo {
            rigs,
            frames,
            threads,
            out,
            gif,
        } => with_threads(threads, || {
            demo::run(&demo::DemoArgs {
                rigs,
                frames,
                threads,
                out,
                gif,
            })
        }),
        Command::Sample {
            file,
            animation,
            times,
            weight,
            no_loop,
        } => sample::run(&sample::SampleArgs {
            file,
            animation,
            times,
            weight,
            no_loop,
        }),
        Command::Convert { input, output } => convert::run(&input, &output),
        Command::Query {
            file,
            time,
            animation,
            mask,
            visible_only,
            boxed,
            sphere,
            ray,
            camera,
            target,
            up,
            fov_y,
            aspect,
            near,
            far,
        } => query::run(&query::QueryArgs {
            file,
            time,
            animation,
            mask,
            visible_only,
            shape: query::ShapeArgs {
                boxed,
                sphere,
                ray,
                camera,
                target,
                up,
                fov_y,
                aspect,
                near,
                far,
            },
        }),
        Command::Inspect { file, dot } => inspect::run(&file, dot),
        Command::Plot {
            file,
            animation,
            node,
            scene,
            time,
            out,
            gif,
        } => plot::run(&plot::PlotArgs {
            file,
            animation,
            node,
            scene,
            time,
            out,
            gif,
        }),
        Command::Bench {
            scene,
            workload,
            threads,
            frames,
            nodes,
            tracked,
            json,
        } => with_threads(threads, || {
            bench::run(&bench::BenchArgs {
                scene,
                workload,
                threads,
                frames,
                nodes,
                tracked,
                json,
            })
        }),
    };
    // Flushes what is buffered (a reader that has gone is not an error).
    let result =
        result.and_then(|()| std::io::Write::flush(&mut std::io::stdout()).map_err(stdout_failure));
    // A closed standard error is not worth a panic either.
    let report = |msg: &str| {
        let _ = std::io::Write::write_all(
            &mut std::io::stderr(),
            format!("hecs-scene: {msg}\n").as_bytes(),
        );
    };
    match result {
        Ok(()) | Err(Failure::Closed) => ExitCode::SUCCESS,
        Err(Failure::Usage(msg)) => {
            report(&msg);
            ExitCode::from(2)
        }
        Err(Failure::Input(msg)) => {
            report(&msg.replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}

/// Per-phase frame times and their summary table.
pub(crate) struct Timing {
    names: Vec<&'static str>,
    samples: Vec<Vec<Duration>>,
}

impl Timing {
    pub(crate) fn new(names: &[&'static str]) -> Self {
        Self {
            names: names.to_vec(),
            samples: vec![Vec::new(); names.len()],
        }
    }

    pub(crate) fn push(&mut self, times: &[Duration]) {
        for (s, &t) in self.samples.iter_mut().zip(times) {
            s.push(t);
        }
    }

    /// The `q` quantile (nearest rank) of `v`, sorting it.
    pub(crate) fn percentile(v: &mut [Duration], q: f64) -> Duration {
        v.sort();
        if v.is_empty() {
            return Duration::ZERO;
        }
        let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len());
        v[rank - 1]
    }

    pub(crate) fn print(&mut self, nodes: usize) -> Result<(), Failure> {
        outln!(
            "{:<10} {:>12} {:>12} {:>14} {:>14}",
            "phase",
            "median ms",
            "p95 ms",
            "median ns/node",
            "p95 ns/node"
        );
        for (name, s) in self.names.iter().zip(&mut self.samples) {
            let m = Self::percentile(s, 0.5).as_secs_f64();
            let p = Self::percentile(s, 0.95).as_secs_f64();
            outln!(
                "{:<10} {:>12.3} {:>12.3} {:>14.2} {:>14.2}",
                name,
                m * 1e3,
                p * 1e3,
                m * 1e9 / nodes as f64,
                p * 1e9 / nodes as f64
            );
        }
        Ok(())
    }
}
