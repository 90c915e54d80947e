//! The offline subcommands (`motionsmith loop ...`): read clips from files
//! or stdin, run the endpoint's own operation, write BVH or JSON.
//!
//! Each subcommand builds the operation's request type ([`crate::ops`])
//! from its flags and calls the same function the endpoint's handler calls
//! (`LoopParams::loop_clip`, `ConnectRequest::connect`, ...), so for the
//! same input and options the output is byte for byte the endpoint's
//! answer. This module only reads and writes files and turns failures into
//! a message on stderr and an exit code:
//!
//! | code | meaning |
//! |------|---------|
//! | 0 | success |
//! | 1 | the input was refused (what the endpoint answers with a 4xx problem) |
//! | 2 | usage error (unknown flag, bad flag value) |
//! | 3 | a file could not be read or written |
//! | 4 | internal error (the endpoint's 500; its cause is printed) |

pub mod args;
pub mod command;
mod skeletons;

use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;

pub use args::Operation;
use args::{
    AnalyzeArgs, BlendArgs, ClipOutput, ConnectArgs, EmphasizeArgs, EncodingArgs, EvaluateArgs,
    ExtractCycleArgs, InspectArgs, JsonOutput, LoopArgs, MirrorArgs, ScoreArgs, VariationsArgs,
};

use crate::domain::bvh::{self, Bvh, BvhLimits};
use crate::domain::gait::GaitModel;
use crate::domain::interrupt::Never;
use crate::ops::analyze::{self, AnalyzeOptions, AnalyzeResponse, MotionInput};
use crate::ops::answer::{ClipAnswer, ClipFormat, Output};
use crate::ops::cycle::CycleParams;
use crate::ops::edit::{BlendInput, BlendRequest, ConnectRequest, EvaluateParams, LoopParams};
use crate::ops::gait::{EmphasizeBody, ScoreBody};
use crate::ops::inspect::InspectResponse;
use crate::ops::labels::{self, LabelTable};
use crate::ops::mirror::MirrorParams;
use crate::ops::models;
use crate::ops::problem::Problem;
use crate::ops::variations::VariationsBody;

/// Exit code: the input was refused.
pub const EXIT_INPUT: u8 = 1;
/// Exit code: bad command line (clap's own code for usage errors).
pub const EXIT_USAGE: u8 = 2;
/// Exit code: a file could not be read or written.
pub const EXIT_IO: u8 = 3;
/// Exit code: internal error.
pub const EXIT_INTERNAL: u8 = 4;

/// Runs one offline operation; failures are reported on stderr.
pub fn run(operation: Operation) -> ExitCode {
    let result = match operation {
        Operation::Inspect(a) => inspect(a),
        Operation::ExtractCycle(a) => extract_cycle(a),
        Operation::Loop(a) => loop_clip(a),
        Operation::Connect(a) => connect(a),
        Operation::Blend(a) => blend(a),
        Operation::Evaluate(a) => evaluate(a),
        Operation::Analyze(a) => analyze(a),
        Operation::Emphasize(a) => emphasize(a),
        Operation::Score(a) => score(a),
        Operation::Mirror(a) => mirror(a),
        Operation::SkeletonMap(a) => skeletons::skeleton_map(a),
        Operation::Retarget(a) => skeletons::retarget(a),
        Operation::Variations(a) => variations(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::BrokenPipe) => ExitCode::from(EXIT_IO),
        Err(failure) => {
            // Nothing more can be done if stderr itself is gone.
            let _ = writeln!(std::io::stderr().lock(), "{failure}");
            ExitCode::from(failure.exit_code())
        }
    }
}

/// Why an operation stopped.
#[derive(Debug)]
enum Failure {
    /// The endpoint would answer this problem; `file` is the input it is
    /// about, when known.
    Input {
        problem: Problem,
        file: Option<String>,
    },
    /// Flags that parse but do not fit together.
    Usage(String),
    Io {
        action: &'static str,
        path: String,
        error: std::io::Error,
    },
    /// The reader of stdout went away; nothing to report.
    BrokenPipe,
}

impl Failure {
    fn exit_code(&self) -> u8 {
        match self {
            Failure::Input { problem, .. } if problem.status >= 500 => EXIT_INTERNAL,
            Failure::Input { .. } => EXIT_INPUT,
            Failure::Usage(_) => EXIT_USAGE,
            Failure::Io { .. } | Failure::BrokenPipe => EXIT_IO,
        }
    }
}

impl std::fmt::Display for Failure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Failure::Input { problem, .. } if problem.cause.is_some() => {
                let cause = problem.cause.as_deref().unwrap_or_default();
                write!(f, "error: internal error: {cause}")
            }
            Failure::Input { problem, file } => {
                write!(
                    f,
                    "error: {} ({}): {}",
                    problem.title, problem.type_, problem.detail
                )?;
                match (file, problem.line, problem.column) {
                    (Some(file), Some(line), Some(column)) => {
                        write!(f, "\n  --> {file}:{line}:{column}")
                    }
                    (Some(file), _, _) => write!(f, "\n  --> {file}"),
                    _ => Ok(()),
                }
            }
            Failure::Usage(message) => write!(f, "error: {message}"),
            Failure::Io {
                action,
                path,
                error,
            } => write!(f, "error: cannot {action} {path}: {error}"),
            Failure::BrokenPipe => Ok(()),
        }
    }
}

/// Which file each request field was read from, to point an error at
/// the file its `field` names; `fallback` is the file of an
/// error naming no field it knows (the one input of a one-clip operation).
struct Sources {
    fields: Vec<(String, String)>,
    fallback: Option<String>,
}

impl Sources {
    fn one(path: &Path) -> Sources {
        Sources {
            fields: Vec::new(),
            fallback: Some(display(path)),
        }
    }

    fn fields(fields: Vec<(String, String)>) -> Sources {
        Sources {
            fields,
            fallback: None,
        }
    }

    /// Each clip of a list request (`motions[k].bvh`) from its file.
    fn motions(paths: &[PathBuf]) -> Sources {
        Sources::fields(
            paths
                .iter()
                .enumerate()
                .map(|(k, p)| (format!("motions[{k}].bvh"), display(p)))
                .collect(),
        )
    }

    fn failure(&self, problem: Problem) -> Failure {
        let named = problem
            .field
            .as_deref()
            .and_then(|field| self.fields.iter().find(|(name, _)| name == field))
            .map(|(_, file)| file.clone());
        Failure::Input {
            file: named.or_else(|| self.fallback.clone()),
            problem,
        }
    }
}

fn display(path: &Path) -> String {
    if is_stdin(path) {
        "<stdin>".into()
    } else {
        path.display().to_string()
    }
}

fn is_stdin(path: &Path) -> bool {
    path.as_os_str() == "-"
}

/// Reads input files; `-` is stdin, which can be read once.
#[derive(Default)]
struct Reader {
    stdin_read: bool,
}

impl Reader {
    fn bytes(&mut self, path: &Path) -> Result<Vec<u8>, Failure> {
        let io = |error| Failure::Io {
            action: "read",
            path: display(path),
            error,
        };
        if is_stdin(path) {
            if self.stdin_read {
                return Err(Failure::Usage(
                    "`-` (stdin) can be given only once".to_string(),
                ));
            }
            self.stdin_read = true;
            let mut bytes = Vec::new();
            std::io::stdin()
                .lock()
                .read_to_end(&mut bytes)
                .map_err(io)?;
            Ok(bytes)
        } else {
            std::fs::read(path).map_err(io)
        }
    }

    /// A clip parsed as the raw-body endpoints parse it.
    fn clip(&mut self, path: &Path, limits: &BvhLimits) -> Result<Bvh, Failure> {
        let bytes = self.bytes(path)?;
        bvh::parse_bytes(&bytes, limits).map_err(|e| Sources::one(path).failure(e.into()))
    }

    /// A clip's text for a request field; invalid UTF-8 is reported as the
    /// parser reports it (with its line and column).
    fn text(&mut self, path: &Path, limits: &BvhLimits) -> Result<String, Failure> {
        let bytes = self.bytes(path)?;
        String::from_utf8(bytes).map_err(|e| {
            let error = match bvh::parse_bytes(e.as_bytes(), limits) {
                Err(parse) => Problem::from(parse),
                Ok(_) => Problem::bad_request("the input is not valid UTF-8"),
            };
            Sources::one(path).failure(error)
        })
    }
}

/// Writes `bytes` to `path`, or to stdout (with a final newline on a
/// terminal, where JSON would otherwise run into the prompt).
fn emit(path: Option<&Path>, bytes: &[u8]) -> Result<(), Failure> {
    match path {
        Some(path) if !is_stdin(path) => std::fs::write(path, bytes).map_err(|error| Failure::Io {
            action: "write",
            path: display(path),
            error,
        }),
        _ => {
            let mut stdout = std::io::stdout().lock();
            let newline = stdout.is_terminal() && !bytes.ends_with(b"\n");
            let written = stdout
                .write_all(bytes)
                .and_then(|()| {
                    if newline {
                        stdout.write_all(b"\n")
                    } else {
                        Ok(())
                    }
                })
                .and_then(|()| stdout.flush());
            written.map_err(|error| {
                if error.kind() == std::io::ErrorKind::BrokenPipe {
                    Failure::BrokenPipe
                } else {
                    Failure::Io {
                        action: "write",
                        path: "<stdout>".into(),
                        error,
                    }
                }
            })
        }
    }
}

/// Writes a clip as the endpoint answers it: the BVH alone, or with
/// `--json` the `{"bvh", "report", "plot"?}` document; the chart, when
/// one was asked for, also goes to `plot_file`.
fn emit_clip<R: Serialize>(
    out: &ClipOutput,
    answer: &ClipAnswer<R>,
    plot_file: Option<&Path>,
) -> Result<(), Failure> {
    if let Some(path) = plot_file {
        // The operations draw a chart whenever `plot` is set.
        let svg = answer
            .plot
            .as_deref()
            .ok_or_else(|| internal(Problem::internal("the operation drew no chart")))?;
        emit(Some(path), svg.as_bytes())?;
    }
    let default = if out.json {
        ClipFormat::Json
    } else {
        ClipFormat::Bvh
    };
    let output = resolve_output(&out.encoding, out.output.as_deref(), default, out.json)?;
    // A refused encoding (a bad `--unit-scale`) is about no input file.
    let encoded = answer.encode(&output).map_err(|problem| Failure::Input {
        problem,
        file: None,
    })?;
    emit(out.output.as_deref(), &encoded.bytes)
}

/// The output of a subcommand: `--format`, else the `--output` file's
/// extension (`.glb`, `.gltf`), else `default`; `json_flag` (`--json` or
/// inspect's `--bvh`) must agree with `--format`.
fn resolve_output(
    encoding: &EncodingArgs,
    path: Option<&Path>,
    default: ClipFormat,
    flag: bool,
) -> Result<Output, Failure> {
    if flag && encoding.format.is_some_and(|f| f != default) {
        return Err(Failure::Usage(format!(
            "`--format` contradicts the flag asking for `{}`",
            serde_json::to_value(default).map_or_else(|_| String::new(), |v| v.to_string())
        )));
    }
    let by_extension = path
        .and_then(|p| p.extension())
        .and_then(|e| e.to_str())
        .and_then(|e| match e.to_ascii_lowercase().as_str() {
            "glb" => Some(ClipFormat::Glb),
            "gltf" => Some(ClipFormat::Gltf),
            _ => None,
        });
    let format = encoding
        .format
        .or(if flag { None } else { by_extension })
        .unwrap_or(default);
    Ok(encoding.options().resolve(format))
}

fn emit_json<T: Serialize>(out: &JsonOutput, value: &T) -> Result<(), Failure> {
    let bytes = serde_json::to_vec(value).map_err(|e| internal(Problem::internal(e)))?;
    emit(out.output.as_deref(), &bytes)
}

fn internal(problem: Problem) -> Failure {
    Failure::Input {
        problem,
        file: None,
    }
}

fn inspect(a: InspectArgs) -> Result<(), Failure> {
    let clip = Reader::default().clip(&a.input, &a.limits.limits())?;
    let default = if a.bvh {
        ClipFormat::Bvh
    } else {
        ClipFormat::Json
    };
    let output = resolve_output(&a.encoding, a.out.output.as_deref(), default, a.bvh)?;
    let summary = || serde_json::to_vec(&InspectResponse::from(&clip)).map_err(Problem::internal);
    let encoded = output
        .encode_clip(&clip, summary)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    emit(a.out.output.as_deref(), &encoded.bytes)
}

fn extract_cycle(a: ExtractCycleArgs) -> Result<(), Failure> {
    let clip = Reader::default().clip(&a.input, &a.limits.limits())?;
    let params = CycleParams {
        epsilon: a.epsilon,
        energy_share: a.energy_share,
        min_period_s: a.min_period_s,
        max_period_s: a.max_period_s,
        threshold: a.threshold,
        refine_cut: a.refine_cut,
        trim_end: a.trim_end,
        balanced_start: a.balanced_start,
        seam_ratio_limit: a.seam_ratio_limit,
        closing_score_tolerance: a.closing_score_tolerance,
        curve: a.curve,
        plot: a.plot.is_some().then_some(true),
        contacts: a.contact.params(),
    };
    let answer = params
        .extract(&clip, false, &Never)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    // A pipeline reads these to send the cycle on to loop repair.
    for w in &answer.report.warnings {
        warn(&w.message);
    }
    emit_clip(&a.out, &answer, a.plot.as_deref())
}

fn loop_clip(a: LoopArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let mut reader = Reader::default();
    let clip = reader.clip(&a.input, &limits)?;
    let params = LoopParams {
        method: a.method,
        m: a.m,
        n: a.n,
        i: a.i,
        j: a.j,
        cycles: a.cycles,
        extract_cycle: a.extract_cycle,
        plot: a.seam_plot.plot.is_some().then_some(true),
        plot_channel: a.seam_plot.plot_channel.clone(),
        ground: a.ground.params(),
        target: skeletons::target_params(&mut reader, &a.target, &limits)?,
        rest: skeletons::source_rest(&mut reader, &a.rest, &limits)?,
    };
    let answer = params
        .loop_clip(clip, &limits, &Never)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    emit_clip(&a.out, &answer, a.seam_plot.plot.as_deref())
}

fn connect(a: ConnectArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let mut reader = Reader::default();
    let request = ConnectRequest {
        first: reader.text(&a.first, &limits)?,
        second: reader.text(&a.second, &limits)?,
        method: a.method,
        i: a.i,
        j: a.j,
        max_m: a.max_m,
        match_heading: a.match_heading,
        plot: a.seam_plot.plot.is_some().then_some(true),
        plot_channel: a.seam_plot.plot_channel.clone(),
        ground: a.ground.params(),
        target: skeletons::target_params(&mut reader, &a.target, &limits)?,
        rest: skeletons::source_rest(&mut reader, &a.rest, &limits)?,
        output: a.out.encoding.options(),
    };
    let sources = Sources::fields(vec![
        ("first".into(), display(&a.first)),
        ("second".into(), display(&a.second)),
    ]);
    let answer = request.connect(&limits).map_err(|e| sources.failure(e))?;
    emit_clip(&a.out, &answer, a.seam_plot.plot.as_deref())
}

fn blend(a: BlendArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let weights = if a.weights.is_empty() {
        vec![1.0; a.inputs.len()]
    } else if a.weights.len() == a.inputs.len() {
        a.weights.clone()
    } else {
        return Err(Failure::Usage(format!(
            "{} clips but {} weights in --weights",
            a.inputs.len(),
            a.weights.len()
        )));
    };
    let mut reader = Reader::default();
    let mut motions = Vec::with_capacity(a.inputs.len());
    for (path, weight) in a.inputs.iter().zip(weights) {
        motions.push(BlendInput {
            bvh: reader.text(path, &limits)?,
            weight,
        });
    }
    let request = BlendRequest {
        motions,
        frames: a.frames,
        rotation: a.rotation,
        align: a.align,
        ground: a.ground.params(),
        target: skeletons::target_params(&mut reader, &a.target, &limits)?,
        rest: skeletons::source_rest(&mut reader, &a.rest, &limits)?,
        output: a.out.encoding.options(),
    };
    let sources = Sources::motions(&a.inputs);
    let answer = request.blend(&limits).map_err(|e| sources.failure(e))?;
    emit_clip(&a.out, &answer, None)
}

fn evaluate(a: EvaluateArgs) -> Result<(), Failure> {
    let clip = Reader::default().clip(&a.input, &a.limits.limits())?;
    let params = EvaluateParams {
        start_frame: a.start_frame,
        end_frame: a.end_frame,
        contacts: a.contact.params(),
    };
    let answer = params
        .evaluate(&clip)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    emit_json(&a.out, &answer)
}

fn mirror(a: MirrorArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let clip = Reader::default().clip(&a.input, &limits)?;
    let params = MirrorParams {
        pairs: (!a.pairs.is_empty()).then(|| a.pairs.clone()),
        axis: a.axis,
    };
    let answer = params
        .mirror(&clip)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    emit_clip(&a.out, &answer, None)
}

/// One training clip of `analyze` and the labels table that labels it.
struct TrainingFile {
    path: PathBuf,
    /// Index into [`TrainingFiles::tables`].
    table: Option<usize>,
}

/// The training clips of `analyze`'s arguments (folders expanded in name
/// order) and the labels tables they use: `--labels` for every clip, else
/// each folder's own table ([`labels::find_for_folder`]).
struct TrainingFiles {
    files: Vec<TrainingFile>,
    tables: Vec<(PathBuf, LabelTable)>,
    /// Folders given without `--labels` for which no table was found.
    unlabelled_folders: Vec<PathBuf>,
}

fn training_files(a: &AnalyzeArgs, reader: &mut Reader) -> Result<TrainingFiles, Failure> {
    let mut found = TrainingFiles {
        files: Vec::new(),
        tables: Vec::new(),
        unlabelled_folders: Vec::new(),
    };
    let given = match &a.labels {
        Some(path) => Some(found.add_table(reader, path)?),
        None => None,
    };
    for input in &a.inputs {
        if !input.is_dir() {
            found.files.push(TrainingFile {
                path: input.clone(),
                table: given,
            });
            continue;
        }
        let clips = labels::clips_in_folder(input).map_err(|error| Failure::Io {
            action: "read",
            path: display(input),
            error,
        })?;
        let table = match (given, labels::find_for_folder(input)) {
            (Some(k), _) => Some(k),
            (None, Some(path)) => Some(found.add_table(reader, &path)?),
            (None, None) => {
                found.unlabelled_folders.push(input.clone());
                None
            }
        };
        found
            .files
            .extend(clips.into_iter().map(|path| TrainingFile { path, table }));
    }
    Ok(found)
}

impl TrainingFiles {
    /// Reads and parses a labels table (once per file); returns its index.
    fn add_table(&mut self, reader: &mut Reader, path: &Path) -> Result<usize, Failure> {
        if let Some(k) = self.tables.iter().position(|(p, _)| p == path) {
            return Ok(k);
        }
        let bytes = reader.bytes(path)?;
        let table = labels::parse_table(&String::from_utf8_lossy(&bytes))
            .map_err(|e| Sources::fields(vec![("labels".into(), display(path))]).failure(e))?;
        self.tables.push((path.to_path_buf(), table));
        Ok(self.tables.len() - 1)
    }

    /// The labels of one clip: its table's row, or none.
    fn labels_of(&self, file: &TrainingFile) -> std::collections::BTreeMap<String, String> {
        file.table
            .and_then(|k| self.tables.get(k))
            .and_then(|(table_file, table)| labels::row_for(table, table_file, &file.path))
            .cloned()
            .unwrap_or_default()
    }
}

/// A training clip's name: its file name, as a multipart upload names it.
fn clip_name(path: &Path) -> String {
    if is_stdin(path) {
        "stdin.bvh".into()
    } else {
        labels::file_name(path)
    }
}

/// Prints a warning on stderr (nothing more can be done if stderr is gone).
fn warn(message: &str) {
    let _ = writeln!(std::io::stderr().lock(), "warning: {message}");
}

fn analyze(a: AnalyzeArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let mut reader = Reader::default();
    let found = training_files(&a, &mut reader)?;
    let mut motions = Vec::with_capacity(found.files.len());
    for file in &found.files {
        motions.push(MotionInput {
            name: clip_name(&file.path),
            bvh: reader.text(&file.path, &limits)?,
            labels: found.labels_of(file),
        });
    }
    for folder in &found.unlabelled_folders {
        warn(&format!(
            "no {} in {} or its parent, and no --labels: its clips have no labels",
            labels::LABELS_FILE,
            display(folder)
        ));
    }
    let options = AnalyzeOptions {
        frames: a.frames,
        centering: a.centering,
        components: a.components,
        joints: a.joints.clone(),
        cycle: a.cycle,
        representation: a.representation,
        mirror: a.mirror,
    };
    let paths: Vec<PathBuf> = found.files.iter().map(|f| f.path.clone()).collect();
    let sources = Sources::motions(&paths);
    let training = options.training().map_err(|e| sources.failure(e))?;
    let (id, model) = analyze::train_model(
        motions,
        &training,
        options.mirror.unwrap_or(false),
        &limits,
        None,
        &Never,
    )
    .map_err(|e| sources.failure(e))?;
    let analysis = AnalyzeResponse::from_model(&id, &model);
    for warning in &analysis.warnings {
        warn(warning);
    }
    if let Some(report) = &a.report {
        let bytes = serde_json::to_vec(&analysis).map_err(|e| internal(Problem::internal(e)))?;
        emit(Some(report), &bytes)?;
    }
    let bytes = models::export_bytes(&model).map_err(internal)?;
    emit(a.out.output.as_deref(), &bytes)
}

/// An exported model from a file, checked as an inline `model` is.
fn read_model(reader: &mut Reader, path: &Path) -> Result<std::sync::Arc<GaitModel>, Failure> {
    let bytes = reader.bytes(path)?;
    let model = models::decode_exported(&bytes).map_err(|e| Sources::one(path).failure(e))?;
    Ok(std::sync::Arc::new(model))
}

fn emphasize(a: EmphasizeArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let mut reader = Reader::default();
    let model = read_model(&mut reader, &a.model)?;
    let bvh = match &a.input {
        Some(path) => Some(reader.text(path, &limits)?),
        None => None,
    };
    let body = EmphasizeBody {
        model_id: None,
        model: None,
        bvh,
        bvh_rest: skeletons::optional_text(&mut reader, a.bvh_rest.as_deref(), &limits)?,
        features: a.features.clone(),
        components: a.components.clone(),
        speed: a.speed,
        mode: a.mode,
        cycles: a.cycles,
        cycle: a.cycle,
        ground: a.ground.params(),
        target: skeletons::target_params(&mut reader, &a.target, &limits)?,
        output: a.out.encoding.options(),
    };
    // Errors naming no field are about the request (an unknown attribute,
    // say), not a file.
    let mut fields = Vec::new();
    if let Some(path) = &a.input {
        fields.push(("bvh".into(), display(path)));
    }
    let answer = body
        .emphasize(&model, &limits, &Never)
        .map_err(|e| Sources::fields(fields).failure(e))?;
    emit_clip(&a.out, &answer, None)
}

fn score(a: ScoreArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let mut reader = Reader::default();
    let model = read_model(&mut reader, &a.model)?;
    let body = ScoreBody {
        model_id: None,
        model: None,
        bvh: reader.text(&a.input, &limits)?,
        bvh_rest: skeletons::optional_text(&mut reader, a.bvh_rest.as_deref(), &limits)?,
        cycle: a.cycle,
    };
    // Every error is about the clip (no cycle found, say).
    let answer = body
        .score(&model, &limits, &Never)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    emit_json(&a.out, &answer)
}

fn variations(a: VariationsArgs) -> Result<(), Failure> {
    let mut reader = Reader::default();
    let model = read_model(&mut reader, &a.model)?;
    let body = VariationsBody {
        model_id: None,
        model: None,
        count: a.count,
        seed: a.seed,
        cycles: a.cycles,
        features: a.features.clone(),
        speed: a.speed.clone(),
        ground: a.ground.params(),
        output: a.encoding.options(),
    };
    let output = body.output.resolve(ClipFormat::Json);
    // Every error is about the request (the model file was read above).
    let answer = body
        .variations(&model, &output, &Never)
        .map_err(|e| Sources::fields(Vec::new()).failure(e))?;
    if let Some(report) = &a.report {
        let reports: Vec<_> = answer.variations.iter().map(|v| &v.report).collect();
        let bytes = serde_json::to_vec(&reports).map_err(|e| internal(Problem::internal(e)))?;
        emit(Some(report), &bytes)?;
    }
    let Some(dir) = &a.output else {
        let bytes = serde_json::to_vec(&answer).map_err(|e| internal(Problem::internal(e)))?;
        return emit(None, &bytes);
    };
    std::fs::create_dir_all(dir).map_err(|error| Failure::Io {
        action: "create",
        path: display(dir),
        error,
    })?;
    for v in &answer.variations {
        let path = dir.join(format!("variation-{:03}.bvh", v.report.index));
        emit(Some(&path), v.bvh.as_bytes())?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_internal_error_prints_its_cause_offline() {
        let failure = internal(Problem::internal("disk on fire"));
        assert_eq!(failure.exit_code(), EXIT_INTERNAL);
        let text = failure.to_string();
        assert_eq!(text, "error: internal error: disk on fire");
        assert!(!text.contains("log"), "{text}");
    }

    #[test]
    fn a_problem_points_at_the_file_of_its_field_else_the_fallback() {
        let sources = Sources {
            fields: vec![
                ("first".into(), "a.bvh".into()),
                ("second".into(), "b.bvh".into()),
            ],
            fallback: Some("c.bvh".into()),
        };
        let file = |problem: Problem| match sources.failure(problem) {
            Failure::Input { file, .. } => file,
            other => panic!("not an input failure: {other:?}"),
        };
        let parse = Problem::bad_request("bad").at(2, 1).in_field("second");
        assert_eq!(file(parse).as_deref(), Some("b.bvh"));
        // The detail's text plays no part: only the field does.
        assert_eq!(
            file(Problem::bad_request("first: x")).as_deref(),
            Some("c.bvh")
        );
        assert_eq!(
            file(Problem::bad_request("x").in_field("m")).as_deref(),
            Some("c.bvh")
        );
    }
}
