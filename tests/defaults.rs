//! Every default an option's documentation states, in the OpenAPI document
//! and in each subcommand's `--help`, is the value the code uses: the
//! domain's `Default`s (and the few defaults of the operations layer).
//!
//! A stated default is `(default 0.1)`, `Default false.`, `` `mean`
//! (default) `` or, as the first words of a description, `` `auto`
//! (default: ...) ``; a `(default: the set's mean cycle length)` describes
//! a computed default and is not checked.

use std::collections::BTreeMap;

use clap::CommandFactory;
use motionsmith::cli::command::Cli;
use motionsmith::domain::cycle::CycleOptions;
use motionsmith::domain::edit::{
    BlendAlign, BlendOptions, BlendRotation, ConnectOptions, LoopOptions,
};
use motionsmith::domain::gait::{DEFAULT_COMPONENTS, EmphasisRequest, TrainingOptions};
use motionsmith::domain::gltf::GltfOptions;
use motionsmith::domain::synth::{FootModel, SkeletonKind, SynthMotion, WalkerParams};
use motionsmith::ops::answer::BvhForm;
use motionsmith::ops::edit::{Align, Method, Rotation};
use motionsmith::ops::ground::{DEFAULT_CONTACTS, DEFAULT_FOOT_LOCK, RootMotionParam};
use motionsmith::ops::plots::{DEFAULT_IMPORTANCE_COMPONENT, DEFAULT_SCORES_X, DEFAULT_SCORES_Y};
use motionsmith::ops::retarget::RestPoseParam;
use motionsmith::ops::variations;
use serde_json::Value;

/// The serde name of an option value (`"auto"` for `Method::Auto`).
fn name_of<T: serde::Serialize>(value: T) -> String {
    match serde_json::to_value(value).expect("serialises") {
        Value::String(s) => s,
        other => other.to_string(),
    }
}

/// The default the code uses, by operation (the CLI subcommand's name)
/// and option.
fn code_defaults() -> BTreeMap<(&'static str, &'static str), String> {
    let cycle = CycleOptions::default();
    let looping = LoopOptions::default();
    let connect = ConnectOptions::default();
    let training = TrainingOptions::default();
    let emphasis = EmphasisRequest::default();
    let walker = WalkerParams::default();
    // Options the operations layer adds to the domain's: a chart, the A(tau)
    // curve and a first cycle extraction are made only when asked.
    let not_asked = false.to_string();
    let rotation = match BlendOptions::default().rotation {
        BlendRotation::Slerp => Rotation::Slerp,
        _ => Rotation::Average,
    };
    let align = match BlendOptions::default().align {
        BlendAlign::Auto => Align::Auto,
        BlendAlign::Phase => Align::Phase,
        BlendAlign::Steps => Align::Steps,
        BlendAlign::Dtw => Align::Dtw,
        _ => Align::Off,
    };
    let skeleton = match walker.skeleton {
        SkeletonKind::Bandai => "bandai",
        _ => "cmu",
    };
    let motion = match walker.motion {
        SynthMotion::Walk => "walk",
        SynthMotion::Run => "run",
        _ => "wave-right-hand",
    };
    let contacts = ("contacts", DEFAULT_CONTACTS.to_string());
    let foot_lock = ("foot_lock", DEFAULT_FOOT_LOCK.to_string());
    let root_motion = ("root_motion", name_of(RootMotionParam::default()));
    let target_rest = ("target_rest", name_of(RestPoseParam::default()));
    let ground = vec![contacts.clone(), foot_lock.clone(), root_motion.clone()];
    let feet = match walker.feet {
        FootModel::Planted => "planted",
        _ => "swinging",
    };
    let table: [(&str, Vec<(&str, String)>); 13] = [
        (
            "extract-cycle",
            vec![
                ("epsilon", cycle.epsilon.to_string()),
                ("energy_share", cycle.energy_share.to_string()),
                ("min_period_s", cycle.min_period_s.to_string()),
                ("max_period_s", cycle.max_period_s.to_string()),
                ("threshold", cycle.threshold.to_string()),
                ("refine_cut", cycle.refine_cut.to_string()),
                ("trim_end", cycle.trim_end.to_string()),
                ("balanced_start", cycle.balanced_start.to_string()),
                ("seam_ratio_limit", cycle.seam_ratio_limit.to_string()),
                (
                    "closing_score_tolerance",
                    cycle.closing_score_tolerance.to_string(),
                ),
                ("curve", cycle.include_curve.to_string()),
                ("plot", not_asked.clone()),
                contacts.clone(),
            ],
        ),
        (
            "loop",
            vec![
                ("method", name_of(Method::from(looping.method))),
                ("m", looping.m.to_string()),
                ("n", looping.n.to_string()),
                ("i", looping.i.to_string()),
                ("j", looping.j.to_string()),
                ("cycles", looping.cycles.to_string()),
                ("extract_cycle", not_asked.clone()),
                ("plot", not_asked.clone()),
                contacts.clone(),
                foot_lock.clone(),
                root_motion.clone(),
                target_rest.clone(),
            ],
        ),
        (
            "connect",
            vec![
                ("method", name_of(Method::from(connect.method))),
                ("i", connect.i.to_string()),
                ("j", connect.j.to_string()),
                ("max_m", connect.max_m.to_string()),
                ("match_heading", connect.match_heading.to_string()),
                ("plot", not_asked),
                contacts.clone(),
                foot_lock.clone(),
                root_motion.clone(),
                target_rest.clone(),
            ],
        ),
        (
            "blend",
            vec![
                ("rotation", name_of(rotation)),
                ("align", name_of(align)),
                contacts.clone(),
                foot_lock.clone(),
                root_motion.clone(),
                target_rest.clone(),
            ],
        ),
        (
            "evaluate",
            vec![("start_frame", 0.to_string()), contacts.clone()],
        ),
        (
            "analyze",
            vec![
                ("centering", name_of(training.centering)),
                ("components", DEFAULT_COMPONENTS.to_string()),
                ("cycle", name_of(training.cycle)),
                ("representation", name_of(training.representation)),
                ("mirror", false.to_string()),
            ],
        ),
        (
            "retarget",
            vec![
                ("rest", name_of(RestPoseParam::default())),
                contacts.clone(),
                foot_lock.clone(),
                root_motion.clone(),
            ],
        ),
        (
            "emphasize",
            vec![
                ("speed", emphasis.speed.to_string()),
                ("mode", name_of(emphasis.mode)),
                ("cycles", emphasis.cycles.to_string()),
                contacts.clone(),
                foot_lock.clone(),
                root_motion.clone(),
                target_rest.clone(),
            ],
        ),
        (
            "variations",
            vec![
                ("seed", variations::DEFAULT_SEED.to_string()),
                ("cycles", variations::DEFAULT_CYCLES.to_string()),
                ("spread", variations::DEFAULT_SPREAD.to_string()),
                contacts,
                foot_lock,
                root_motion,
            ],
        ),
        // The shared ground options' schemas (flattened into each edit's).
        ("ground", ground),
        // The edits' shared `target` options.
        ("target", vec![target_rest]),
        (
            "synth",
            vec![
                ("skeleton", skeleton.to_string()),
                ("motion", motion.to_string()),
                ("feet", feet.to_string()),
                // A GET from a browser or curl gets the clip itself.
                ("format", "bvh".to_string()),
            ],
        ),
        (
            "plots",
            vec![
                ("x", DEFAULT_SCORES_X.to_string()),
                ("y", DEFAULT_SCORES_Y.to_string()),
                ("component", DEFAULT_IMPORTANCE_COMPONENT.to_string()),
            ],
        ),
    ];
    // The output options of every clip answer (`OutputOptions`, also each
    // clip endpoint's query parameters and subcommand flags).
    let output = vec![
        ("bvh_form", name_of(BvhForm::default())),
        ("unit_scale", GltfOptions::default().unit_scale.to_string()),
    ];
    let clip_answers = [
        "output",
        "inspect",
        "synth",
        "extract-cycle",
        "loop",
        "connect",
        "blend",
        "emphasize",
        "mirror",
        "retarget",
        "variations",
    ];
    table
        .into_iter()
        .chain(clip_answers.map(|op| (op, output.clone())))
        .flat_map(|(op, options)| options.into_iter().map(move |(o, v)| ((op, o), v)))
        .collect()
}

/// The defaults a description states: literal values and enum names.
fn stated_defaults(text: &str) -> Vec<String> {
    let text = text.replace('\n', " ");
    let mut found = Vec::new();
    for marker in ["(default ", "Default "] {
        for (at, _) in text.match_indices(marker) {
            let rest = &text[at + marker.len()..];
            let token: String = rest
                .chars()
                .take_while(|c| !c.is_whitespace() && !"),;:".contains(*c))
                .collect();
            found.push(token.trim_end_matches('.').to_string());
        }
    }
    for (at, _) in text.match_indices(" (default") {
        let after = &text[at + " (default".len()..];
        let before = &text[..at];
        let word = before
            .rsplit(' ')
            .next()
            .unwrap_or("")
            .trim_matches('`')
            .to_string();
        let first_words = before.split(' ').count() == 1;
        if after.starts_with(')') || (first_words && after.starts_with(':')) {
            found.push(word);
        }
    }
    found
}

fn same(stated: &str, code: &str) -> bool {
    match (stated.parse::<f64>(), code.parse::<f64>()) {
        (Ok(a), Ok(b)) => a == b,
        _ => stated == code,
    }
}

/// Checks each stated default of `(operation, option, description)`;
/// returns the mismatches and the stated defaults the table lacks.
fn check(described: &[(String, String, String)]) -> (Vec<String>, usize) {
    let code = code_defaults();
    let mut problems = Vec::new();
    let mut checked = 0;
    for (op, option, text) in described {
        for stated in stated_defaults(text) {
            checked += 1;
            match code.get(&(op.as_str(), option.as_str())) {
                Some(value) if same(&stated, value) => {}
                Some(value) => problems.push(format!(
                    "{op} `{option}`: documented default {stated}, the code uses {value}: {text}"
                )),
                None => problems.push(format!(
                    "{op} `{option}`: documented default {stated} has no code value in this test: {text}"
                )),
            }
        }
    }
    (problems, checked)
}

/// The operation of an OpenAPI schema or path.
fn operation_of(name: &str) -> Option<&'static str> {
    let table = [
        ("CycleParams", "extract-cycle"),
        ("CycleRequest", "extract-cycle"),
        ("/v1/extract-cycle", "extract-cycle"),
        ("LoopParams", "loop"),
        ("LoopRequest", "loop"),
        ("/v1/loop", "loop"),
        ("ConnectRequest", "connect"),
        ("/v1/connect", "connect"),
        ("BlendRequest", "blend"),
        ("/v1/blend", "blend"),
        ("EvaluateParams", "evaluate"),
        ("EvaluateRequest", "evaluate"),
        ("/v1/evaluate", "evaluate"),
        ("AnalyzeOptions", "analyze"),
        ("MirrorParams", "mirror"),
        ("MirrorRequest", "mirror"),
        ("/v1/mirror", "mirror"),
        ("AnalyzeRequest", "analyze"),
        ("/v1/analyze", "analyze"),
        ("EmphasizeBody", "emphasize"),
        ("/v1/emphasize", "emphasize"),
        ("ScoreBody", "score"),
        ("VariationsBody", "variations"),
        ("FeatureConditionIn", "variations"),
        ("SpeedConditionIn", "variations"),
        ("/v1/variations", "variations"),
        ("/v1/score", "score"),
        ("/v1/synth", "synth"),
        ("ContactParams", "ground"),
        ("GroundParams", "ground"),
        ("/v1/inspect", "inspect"),
        ("OutputOptions", "output"),
        ("RetargetBody", "retarget"),
        ("/v1/retarget", "retarget"),
        ("SkeletonMapBody", "skeleton-map"),
        ("TargetParams", "target"),
        ("/v1/skeleton/map", "skeleton-map"),
    ];
    if name.starts_with("/v1/models/") && name.contains("/plots/") {
        return Some("plots");
    }
    table.iter().find(|(n, _)| *n == name).map(|(_, op)| *op)
}

/// Every description string inside `value`.
fn descriptions(value: &Value, out: &mut Vec<String>) {
    match value {
        Value::Object(map) => {
            for (key, v) in map {
                match (key.as_str(), v) {
                    ("description", Value::String(s)) => out.push(s.clone()),
                    _ => descriptions(v, out),
                }
            }
        }
        Value::Array(items) => items.iter().for_each(|v| descriptions(v, out)),
        _ => {}
    }
}

#[test]
fn openapi_descriptions_state_the_defaults_the_code_uses() {
    let doc = serde_json::to_value(motionsmith::api::openapi()).expect("OpenAPI JSON");
    let mut described = Vec::new();
    let mut unplaced = Vec::new();
    let mut place = |owner: &str, option: &str, texts: Vec<String>| {
        for text in texts {
            if stated_defaults(&text).is_empty() {
                continue;
            }
            match operation_of(owner) {
                Some(op) => described.push((op.to_string(), option.to_string(), text)),
                None => unplaced.push(format!("{owner} `{option}`: {text}")),
            }
        }
    };
    let schemas = doc["components"]["schemas"].as_object().expect("schemas");
    for (schema, body) in schemas {
        // A schema with flattened parts lists its own properties in one
        // member of an `allOf`.
        let parts = std::iter::once(body).chain(body["allOf"].as_array().into_iter().flatten());
        for part in parts {
            let Some(properties) = part.get("properties").and_then(Value::as_object) else {
                continue;
            };
            for (option, property) in properties {
                let mut texts = Vec::new();
                descriptions(property, &mut texts);
                place(schema, option, texts);
            }
        }
    }
    let paths = doc["paths"].as_object().expect("paths");
    for (path, methods) in paths {
        for operation in methods.as_object().into_iter().flat_map(|m| m.values()) {
            for parameter in operation["parameters"].as_array().into_iter().flatten() {
                let option = parameter["name"].as_str().unwrap_or("");
                let mut texts = Vec::new();
                descriptions(parameter, &mut texts);
                place(path, option, texts);
            }
        }
    }
    assert!(
        unplaced.is_empty(),
        "stated defaults outside a known operation:\n{}",
        unplaced.join("\n")
    );
    let (problems, checked) = check(&described);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(checked >= 30, "only {checked} stated defaults found");
}

#[test]
fn cli_help_states_the_defaults_the_code_uses() {
    let cli = Cli::command();
    let mut described = Vec::new();
    for sub in cli.get_subcommands() {
        let op = sub.get_name();
        if matches!(op, "serve" | "healthcheck" | "inspect" | "help") {
            continue;
        }
        for arg in sub.get_arguments() {
            let Some(long) = arg.get_long() else { continue };
            let help = arg
                .get_long_help()
                .or(arg.get_help())
                .map(ToString::to_string)
                .unwrap_or_default();
            described.push((op.to_string(), long.replace('-', "_"), help));
        }
    }
    let (problems, checked) = check(&described);
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(checked >= 25, "only {checked} stated defaults found");
}

#[test]
fn ops_enum_defaults_are_the_domains() {
    use motionsmith::domain::edit::SeamMethod;
    assert_eq!(
        SeamMethod::from(Method::default()),
        LoopOptions::default().method
    );
    assert_eq!(
        SeamMethod::from(Method::default()),
        ConnectOptions::default().method
    );
    assert_eq!(
        Rotation::default() == Rotation::Slerp,
        BlendOptions::default().rotation == BlendRotation::Slerp
    );
}
