//! The offline subcommands (`motionsmith loop ...`): read clips from files
//! or stdin, run the endpoint's own operation, write BVH or JSON.
//!
//! Each subcommand builds the endpoint's request type from its flags and
//! calls the same function the handler calls (`LoopParams::loop_clip`,
//! `ConnectRequest::connect`, ...), so for the same input and options the
//! output is byte for byte the endpoint's answer. This module only does the
//! I/O and turns failures into a message on stderr and an exit code:
//!
//! | code | meaning |
//! |------|---------|
//! | 0 | success |
//! | 1 | the input was refused (what the endpoint answers with a 4xx problem) |
//! | 2 | usage error (unknown flag, bad flag value) |
//! | 3 | a file could not be read or written |
//! | 4 | internal error (the endpoint's 500) |

pub mod args;

use std::io::{IsTerminal, Read, Write};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

use serde::Serialize;

pub use args::Operation;
use args::{
    AnalyzeArgs, BlendArgs, ClipOutput, ConnectArgs, EmphasizeArgs, EvaluateArgs, ExtractCycleArgs,
    InspectArgs, JsonOutput, LoopArgs, ScoreArgs,
};

use crate::api::analyze::{self, AnalyzeOptions, AnalyzeResponse, MotionInput};
use crate::api::cycle::CycleParams;
use crate::api::edit::{BlendInput, BlendRequest, ConnectRequest, EvaluateParams, LoopParams};
use crate::api::emphasize::{EmphasizeBody, ScoreBody};
use crate::api::error::{ApiError, Problem};
use crate::api::inspect::InspectResponse;
use crate::api::models;
use crate::api::output::ClipAnswer;
use crate::domain::bvh::{self, Bvh, BvhLimits};
use crate::domain::gait::GaitModel;
use crate::domain::interrupt::Never;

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
        problem: Box<Problem>,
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

/// Which input each request field came from, to point an error at a file:
/// `("first", a.bvh)` matches a detail starting with `first: `; the field
/// `""` is the file of an error naming no field.
struct Sources(Vec<(String, String)>);

impl Sources {
    fn one(path: &Path) -> Sources {
        Sources(vec![(String::new(), display(path))])
    }

    fn failure(&self, error: ApiError) -> Failure {
        let problem = error.problem();
        let named = self.0.iter().find(|(field, _)| {
            !field.is_empty()
                && problem
                    .detail
                    .strip_prefix(field.as_str())
                    .is_some_and(|rest| rest.starts_with(": "))
        });
        let file = named
            .or_else(|| self.0.iter().find(|(field, _)| field.is_empty()))
            .map(|(_, file)| file.clone());
        Failure::Input {
            problem: Box::new(problem),
            file,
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
                Err(parse) => ApiError::from(parse),
                Ok(_) => ApiError::bad_request("the input is not valid UTF-8"),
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
            .ok_or_else(|| internal(ApiError::internal("the operation drew no chart")))?;
        emit(Some(path), svg.as_bytes())?;
    }
    let bytes = if out.json {
        answer.json().map_err(internal)?
    } else {
        bvh::write(&answer.clip).into_bytes()
    };
    emit(out.output.as_deref(), &bytes)
}

fn emit_json<T: Serialize>(out: &JsonOutput, value: &T) -> Result<(), Failure> {
    let bytes = serde_json::to_vec(value).map_err(|e| internal(ApiError::internal(e)))?;
    emit(out.output.as_deref(), &bytes)
}

fn internal(error: ApiError) -> Failure {
    Failure::Input {
        problem: Box::new(error.problem()),
        file: None,
    }
}

fn inspect(a: InspectArgs) -> Result<(), Failure> {
    let clip = Reader::default().clip(&a.input, &a.limits.limits())?;
    if a.bvh {
        emit(a.out.output.as_deref(), bvh::write(&clip).as_bytes())
    } else {
        emit_json(&a.out, &InspectResponse::from(&clip))
    }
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
        curve: a.curve,
        plot: a.plot.is_some().then_some(true),
    };
    let answer = params
        .extract(&clip, false)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    emit_clip(&a.out, &answer, a.plot.as_deref())
}

fn loop_clip(a: LoopArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let clip = Reader::default().clip(&a.input, &limits)?;
    let params = LoopParams {
        method: a.method,
        m: a.m,
        n: a.n,
        i: a.i,
        j: a.j,
        cycles: a.cycles,
        extract_cycle: a.extract_cycle,
        plot: a.plot.is_some().then_some(true),
        plot_channel: a.plot_channel.clone(),
    };
    let answer = params
        .loop_clip(clip, &limits)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    emit_clip(&a.out, &answer, a.plot.as_deref())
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
        plot: a.plot.is_some().then_some(true),
        plot_channel: a.plot_channel.clone(),
    };
    let sources = Sources(vec![
        ("first".into(), display(&a.first)),
        ("second".into(), display(&a.second)),
    ]);
    let answer = request.connect(&limits).map_err(|e| sources.failure(e))?;
    emit_clip(&a.out, &answer, a.plot.as_deref())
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
    };
    let sources = Sources(
        a.inputs
            .iter()
            .enumerate()
            .map(|(k, p)| (format!("motions[{k}].bvh"), display(p)))
            .collect(),
    );
    let answer = request.blend(&limits).map_err(|e| sources.failure(e))?;
    emit_clip(&a.out, &answer, None)
}

fn evaluate(a: EvaluateArgs) -> Result<(), Failure> {
    let clip = Reader::default().clip(&a.input, &a.limits.limits())?;
    let params = EvaluateParams {
        start_frame: a.start_frame,
        end_frame: a.end_frame,
    };
    let answer = params
        .evaluate(&clip)
        .map_err(|e| Sources::one(&a.input).failure(e))?;
    emit_json(&a.out, &answer)
}

/// The BVH files of `analyze`'s arguments (folders expanded in name
/// order) and the labels file to use.
fn training_files(a: &AnalyzeArgs) -> Result<(Vec<PathBuf>, Option<PathBuf>), Failure> {
    let mut files = Vec::new();
    let mut folder_labels = None;
    for input in &a.inputs {
        if !input.is_dir() {
            files.push(input.clone());
            continue;
        }
        let entries = std::fs::read_dir(input).map_err(|error| Failure::Io {
            action: "read",
            path: display(input),
            error,
        })?;
        let mut found: Vec<PathBuf> = entries
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.is_file() && p.extension().is_some_and(|x| x.eq_ignore_ascii_case("bvh")))
            .collect();
        found.sort();
        files.extend(found);
        let labels = input.join("labels.csv");
        if folder_labels.is_none() && labels.is_file() {
            folder_labels = Some(labels);
        }
    }
    Ok((files, a.labels.clone().or(folder_labels)))
}

/// A training clip's name: its file name, as a multipart upload names it.
fn clip_name(path: &Path) -> String {
    if is_stdin(path) {
        return "stdin.bvh".into();
    }
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

fn analyze(a: AnalyzeArgs) -> Result<(), Failure> {
    let limits = a.limits.limits();
    let (files, labels) = training_files(&a)?;
    let mut reader = Reader::default();
    let mut motions = Vec::with_capacity(files.len());
    for path in &files {
        motions.push(MotionInput {
            name: clip_name(path),
            bvh: reader.text(path, &limits)?,
            labels: Default::default(),
        });
    }
    if let Some(path) = &labels {
        let bytes = reader.bytes(path)?;
        let text = String::from_utf8_lossy(&bytes);
        analyze::apply_labels(&mut motions, &text)
            .map_err(|e| Sources(vec![("labels".into(), display(path))]).failure(e))?;
    }
    let options = AnalyzeOptions {
        frames: a.frames,
        centering: a.centering,
        components: a.components,
        joints: a.joints.clone(),
        cycle: a.cycle,
        representation: a.representation,
    };
    let sources = Sources(
        files
            .iter()
            .enumerate()
            .map(|(k, p)| (format!("motions[{k}].bvh"), display(p)))
            .collect(),
    );
    let training = options.training().map_err(|e| sources.failure(e))?;
    let (id, model) = analyze::train_model(motions, &training, &limits, None, &Never)
        .map_err(|e| sources.failure(e))?;
    if let Some(report) = &a.report {
        let analysis = AnalyzeResponse::from_model(&id, &model);
        let bytes = serde_json::to_vec(&analysis).map_err(|e| internal(ApiError::internal(e)))?;
        emit(Some(report), &bytes)?;
    }
    let bytes = models::export_bytes(&model).map_err(internal)?;
    emit(a.out.output.as_deref(), &bytes)
}

/// An exported model from a file, checked as an inline `model` is.
fn read_model(reader: &mut Reader, path: &Path) -> Result<std::sync::Arc<GaitModel>, Failure> {
    let bytes = reader.bytes(path)?;
    let sources = Sources::one(path);
    let model: GaitModel = serde_json::from_slice(&bytes).map_err(|e| {
        sources.failure(
            ApiError::unprocessable(format!("not an exported model: {e}"))
                .with_type("models/invalid"),
        )
    })?;
    models::validated(model).map_err(|e| sources.failure(e))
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
        features: a.features.clone(),
        components: a.components.clone(),
        speed: a.speed,
        mode: a.mode,
        cycles: a.cycles,
        cycle: a.cycle,
    };
    // Errors naming no field are about the request (an unknown attribute,
    // say), not a file.
    let mut sources = Vec::new();
    if let Some(path) = &a.input {
        sources.push(("bvh".into(), display(path)));
    }
    let answer = body
        .emphasize(&model, &limits)
        .map_err(|e| Sources(sources).failure(e))?;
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
        cycle: a.cycle,
    };
    // Errors naming no field are about the clip (no cycle found, say).
    let sources = Sources(vec![
        (String::new(), display(&a.input)),
        ("bvh".into(), display(&a.input)),
    ]);
    let answer = body
        .score(&model, &limits)
        .map_err(|e| sources.failure(e))?;
    emit_json(&a.out, &answer)
}
