//! What the documents say, runs. Every `halfway` command that README.md, the guides under docs/
//! and python/README.md show — in a code block of any kind (continuation lines joined) or in an
//! inline code span — is run as typed, in a fresh folder with its placeholders (`model.glb`,
//! `scenes.txt`, …) bound to the bundled assets; so are the Slurm and Kubernetes examples of
//! `examples/pipelines/`, as their schedulers run them, two shards each. Each must exit 0 and
//! write exactly the files it says (the pictures, AOVs, sidecars and log its options name, and
//! nothing else), and those files must hold what the documents promise: no picture blank, the
//! geometry AOVs drawn, the terms summing to the picture, sidecars with the numbers stated (the
//! intrinsics and pose given, the turntable's orbit, the flows' moments, one object per
//! instance), a log line per job.
//!
//! A command deliberately not run (a synopsis with `SCENE...` placeholders, a fragment quoted in
//! prose) is marked in its document: `<!-- not run: WHY -->` on the line before its code block,
//! or right after its code span. [`NOT_RUN`] lists the marked ones, so marking or unmarking a
//! command fails here until the list says so too; and a plain scan of each document for
//! `halfway SUBCOMMAND`, blind to Markdown, must find no command the reader did not account for
//! (none can hide in prose, an HTML block or an indented block).
//!
//! The documents also read whole in a fresh clone: every relative link and `#anchor` of theirs
//! resolves, every test they name as `FILE::TEST` (docs/shading.md names one for each rule of
//! the contract) is a `#[test]` of that file, and every guide with Rust examples is a doctest.
//! Where `../shared` is absent, README's `HALFWAY_GLTF_SAMPLES` finds a copy of Khronos's
//! glTF-Sample-Assets (checked on a folder laid out as one, in a process of its own), and the
//! files the tests read of it (`tests/data/khronos-samples.txt`) are those `../shared` holds.

mod common;

use std::collections::{BTreeSet, HashMap};
use std::path::{Path, PathBuf};
use std::process::Command;

use common::gltf_files::temp_dir;
use exr::prelude::{FlatSamples, ReadChannels, ReadLayers, read};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The commands the documents mark `<!-- not run: WHY -->`, as (WHY, the command's first two
/// words), sorted. A change of a marker (one more, one less, another reason) must change this.
const NOT_RUN: &[(&str, &str)] = &[
    ("a fragment of a command", "halfway render"),
    ("a fragment of a command", "halfway render"),
    ("a fragment of a command", "halfway render"),
    ("a synopsis", "halfway golden"),
    ("a synopsis", "halfway probe"),
    ("the golden suite, which tests/golden_suite.rs runs", "halfway golden"),
    ("the usage synopsis", "halfway adapters"),
    ("the usage synopsis", "halfway compare"),
    ("the usage synopsis", "halfway golden"),
    ("the usage synopsis", "halfway info"),
    ("the usage synopsis", "halfway probe"),
    ("the usage synopsis", "halfway render"),
];

/// The subcommands: `halfway` followed by one of these, or by an option, is a command.
const SUBCOMMANDS: [&str; 7] = ["render", "probe", "adapters", "info", "golden", "compare", "help"];

/// The fraction of a picture's pixels (and of a geometry AOV's) that must differ from its most
/// common value (the background): the documents' pictures draw 4.5% and more (MeshPrimitiveModes'
/// points and lines the least; lavapipe, 2026-12-23), their geometry AOVs 11% and more; a blank
/// or background-only picture has 0.
const MIN_DRAWN: f64 = 0.01;

/// The Markdown documents whose commands run: README.md, every .md under docs/, and
/// python/README.md where there is one; as paths relative to the checkout.
fn documents() -> Vec<PathBuf> {
    let mut docs = vec![PathBuf::from("README.md")];
    let mut stack = vec![PathBuf::from("docs")];
    let mut guides = Vec::new();
    while let Some(dir) = stack.pop() {
        let Ok(entries) = std::fs::read_dir(root().join(&dir)) else { continue };
        for entry in entries {
            let name = dir.join(entry.unwrap().file_name());
            if root().join(&name).is_dir() {
                stack.push(name);
            } else if name.extension().is_some_and(|e| e == "md") {
                guides.push(name);
            }
        }
    }
    guides.sort();
    docs.extend(guides);
    docs.extend(Some(PathBuf::from("python/README.md")).filter(|p| root().join(p).is_file()));
    docs
}

/// How the reader took a `halfway …` text of a document.
#[derive(Clone, Debug, PartialEq)]
enum Kind {
    /// To be run.
    Command,
    /// Marked `<!-- not run: WHY -->`.
    NotRun(String),
    /// A code span of two words, `halfway SUBCOMMAND`: the subcommand's name, if running it bare
    /// is refused for want of its arguments (checked), else a command.
    Name,
}

/// A `halfway …` text of a document: its line, the text (continuations joined) and its kind.
#[derive(Clone, Debug, PartialEq)]
struct Found {
    line: usize,
    text: String,
    kind: Kind,
}

/// Whether `word`, after `halfway `, makes the text a command: a subcommand or an option.
fn is_command_word(word: &str) -> bool {
    SUBCOMMANDS.contains(&word) || word.starts_with('-')
}

/// The lines of `text` where the word `halfway` is followed by a subcommand or an option: a
/// plain scan that knows nothing of Markdown, which the reader's finds must match.
fn plain_scan(text: &str) -> Vec<usize> {
    let mut lines = Vec::new();
    for (i, _) in text.match_indices("halfway") {
        let before = text[..i].chars().next_back();
        let rest = &text[i + "halfway".len()..];
        if before.is_some_and(|c| c.is_alphanumeric() || "_-/.:".contains(c)) || !rest.starts_with(char::is_whitespace)
        {
            continue;
        }
        let word = rest.split_whitespace().next().unwrap_or("");
        if is_command_word(word.trim_end_matches(|c: char| !(c.is_alphanumeric() || c == '-'))) {
            lines.push(1 + text[..i].matches('\n').count());
        }
    }
    lines
}

/// The reason of a block marker, `<!-- not run: WHY -->` alone on its line.
fn block_marker(line: &str) -> Option<String> {
    let inner = line.trim().strip_prefix("<!-- not run:")?.strip_suffix("-->")?;
    Some(inner.trim().to_string())
}

/// A fence's character and length where `line` opens (or closes) a fenced code block.
fn fence(line: &str) -> Option<(char, usize)> {
    let t = line.trim_start();
    let c = t.chars().next().filter(|c| *c == '`' || *c == '~')?;
    let n = t.chars().take_while(|&x| x == c).count();
    (n >= 3).then_some((c, n))
}

/// Every `halfway …` text of `markdown` (the document `doc`): in code blocks, each line (after a
/// `$ ` prompt; continuation lines joined) whose first word is `halfway`, and in code spans,
/// each span that starts with `halfway` and a subcommand or option. A command elsewhere in a
/// line or span, or a marker that marks nothing, fails: the test could not run it as typed.
fn commands_of(doc: &str, markdown: &str) -> Vec<Found> {
    let lines: Vec<&str> = markdown.lines().collect();
    let mut found = Vec::new();
    let mut marker: Option<(usize, String)> = None;
    let mut paragraph: Vec<(usize, &str)> = Vec::new();
    let mut i = 0;
    while i < lines.len() {
        let (n, line) = (i + 1, lines[i]);
        if let Some(why) = block_marker(line) {
            spans_of(doc, &std::mem::take(&mut paragraph), &mut found);
            assert!(marker.is_none(), "{doc}:{n}: a second marker before a code block");
            marker = Some((n, why));
        } else if let Some((c, len)) = fence(line) {
            spans_of(doc, &std::mem::take(&mut paragraph), &mut found);
            let not_run = marker.take().map(|(_, why)| why);
            let mut end = i + 1;
            while end < lines.len()
                && !(fence(lines[end]).is_some_and(|(e, l)| e == c && l >= len)
                    && lines[end].trim().chars().all(|x| x == c))
            {
                end += 1;
            }
            let before = found.len();
            block_commands(doc, &lines[i + 1..end.min(lines.len())], i + 2, not_run.as_deref(), &mut found);
            if let Some(why) = not_run {
                assert!(
                    found.len() > before,
                    "{doc}:{n}: `<!-- not run: {why} -->` marks a block of no halfway command"
                );
            }
            i = end + 1;
            continue;
        } else if line.trim().is_empty() {
            spans_of(doc, &std::mem::take(&mut paragraph), &mut found);
        } else {
            if let Some((m, why)) = &marker {
                panic!("{doc}:{m}: `<!-- not run: {why} -->` is followed by no code block");
            }
            paragraph.push((n, line));
        }
        i += 1;
    }
    spans_of(doc, &paragraph, &mut found);
    if let Some((m, _)) = marker {
        panic!("{doc}:{m}: a marker at the end, before no code block");
    }
    found
}

/// The commands of a code block's `body`, whose first line is line `first`.
fn block_commands(doc: &str, body: &[&str], first: usize, not_run: Option<&str>, found: &mut Vec<Found>) {
    let mut pending: Option<(usize, String)> = None;
    for (k, line) in body.iter().enumerate() {
        let (start, text) = match pending.take() {
            Some((start, head)) => (start, head + line.trim()),
            None => (first + k, line.trim().to_string()),
        };
        if let Some(head) = text.strip_suffix('\\') {
            pending = Some((start, head.to_string()));
            continue;
        }
        let text = text.strip_prefix("$ ").unwrap_or(&text).to_string();
        let mut words = text.split_whitespace();
        let command = words.next() == Some("halfway") && words.next().is_some_and(is_command_word);
        if !command && plain_scan(&text).is_empty() {
            continue;
        }
        let kind = match not_run {
            Some(why) => Kind::NotRun(why.to_string()),
            None if command => Kind::Command,
            None => panic!(
                "{doc}:{start}: `{text}`: a halfway command inside a line cannot be run as typed; give it a line of its own, or mark the block `<!-- not run: WHY -->`"
            ),
        };
        found.push(Found { line: start, text, kind });
    }
}

/// The code spans of a paragraph (`lines`, with their numbers) that are `halfway` commands.
fn spans_of(doc: &str, lines: &[(usize, &str)], found: &mut Vec<Found>) {
    let Some(&(first, _)) = lines.first() else { return };
    let text: String = lines.iter().map(|(_, l)| *l).collect::<Vec<_>>().join("\n");
    let b = text.as_bytes();
    let line_at = |pos: usize| first + text[..pos].matches('\n').count();
    let run = |pos: usize| b[pos..].iter().take_while(|&&c| c == b'`').count();
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'\\' {
            i += 2;
            continue;
        }
        if b[i..].starts_with(b"<!-- not run") {
            panic!("{doc}:{}: a `not run` marker that follows no code span", line_at(i));
        }
        if b[i] != b'`' {
            i += 1;
            continue;
        }
        // A span opens with n backticks and closes with the next run of exactly n (CommonMark).
        let n = run(i);
        let mut close = i + n;
        while close < b.len() && !(b[close] == b'`' && run(close) == n) {
            close += if b[close] == b'`' { run(close) } else { 1 };
        }
        if close >= b.len() {
            i += n;
            continue;
        }
        let content = text[i + n..close].replace('\n', " ");
        let content = match content.strip_prefix(' ').and_then(|c| c.strip_suffix(' ')) {
            Some(inner) if !inner.trim().is_empty() => inner.to_string(),
            _ => content,
        };
        let mut end = close + n;
        let marked = text[end..].strip_prefix("<!-- not run:").map(|rest| {
            let (why, _) = rest.split_once("-->").expect("a marker's end");
            end += "<!-- not run:".len() + why.len() + "-->".len();
            why.trim().to_string()
        });
        let words: Vec<&str> = content.split_whitespace().collect();
        let command = words.first() == Some(&"halfway") && words.get(1).is_some_and(|w| is_command_word(w));
        let at = line_at(i);
        if command || !plain_scan(&content).is_empty() {
            let kind = match marked {
                Some(why) => Kind::NotRun(why),
                None if !command => panic!(
                    "{doc}:{at}: `{content}`: a halfway command inside a span cannot be run as typed; mark it `<!-- not run: WHY -->`"
                ),
                None if words.len() == 2 => Kind::Name,
                None => Kind::Command,
            };
            found.push(Found { line: at, text: words.join(" "), kind });
        } else if let Some(why) = marked {
            panic!("{doc}:{at}: `<!-- not run: {why} -->` marks `{content}`, which is no halfway command");
        }
        i = end;
    }
}

/// Every `halfway …` text of every document, with the document's name; each document's plain
/// scan is checked against what was read.
fn all_commands() -> Vec<(String, Found)> {
    let mut all = Vec::new();
    for doc in documents() {
        let name = doc.display().to_string();
        let text = std::fs::read_to_string(root().join(&doc)).unwrap_or_else(|e| panic!("{name}: {e}"));
        let found = commands_of(&name, &text);
        let mut read: Vec<usize> = found.iter().map(|f| f.line).collect();
        let mut scanned = plain_scan(&text);
        read.sort();
        scanned.sort();
        assert_eq!(
            scanned, read,
            "{name}: the lines where a plain scan finds `halfway SUBCOMMAND` (left) are not those the reader took (right): write each command in a code span or block"
        );
        all.extend(found.into_iter().map(|f| (name.clone(), f)));
    }
    all
}

/// The placeholders of the documents' examples and what they stand for: bundled assets, files
/// of the fixture (`None`: a Khronos sample absent on this machine).
fn bindings() -> Vec<(&'static str, Option<String>)> {
    let sample = |path: &str| common::sample_path(path).map(|p| p.display().to_string());
    vec![
        ("models/*.glb", Some("assets/*.gltf".into())),
        ("model.glb", Some("assets/spheres.gltf".into())),
        ("FILE", Some("assets/spheres.gltf".into())),
        ("LightsPunctualLamp.gltf", sample("LightsPunctualLamp/glTF/LightsPunctualLamp.gltf")),
        ("Fox.gltf", sample("Fox/glTF/Fox.gltf")),
        ("InterpolationTest.glb", sample("InterpolationTest/glTF-Binary/InterpolationTest.glb")),
        ("MeshPrimitiveModes.gltf", sample("MeshPrimitiveModes/glTF/MeshPrimitiveModes.gltf")),
    ]
}

/// `command` with its placeholders bound; `None` where one names an absent sample.
fn bind(command: &str) -> Option<String> {
    let mut words: Vec<String> = command.split(' ').map(str::to_string).collect();
    for (placeholder, value) in bindings() {
        for word in words.iter_mut().filter(|w| w.as_str() == placeholder) {
            *word = value.clone()?;
        }
    }
    Some(words.join(" "))
}

/// A fresh folder as a user's: the bundled assets under `assets/`, a scene list and a cameras
/// file (the `@scenes.txt` and `cameras.json` of the examples), the `dataset.json` and
/// `labels.json` of docs/datasets.md, and two equal pictures, `A.png` and `B.png`, to compare.
fn fixture(name: &str) -> PathBuf {
    let dir = temp_dir(name);
    std::fs::create_dir_all(dir.join("assets")).unwrap();
    for entry in std::fs::read_dir(root().join("assets")).unwrap() {
        let path = entry.unwrap().path();
        std::fs::copy(&path, dir.join("assets").join(path.file_name().unwrap())).unwrap();
    }
    std::fs::write(dir.join("scenes.txt"), "# two of the bundled scenes\nassets/highlights.gltf\nassets/spots.gltf\n")
        .unwrap();
    let cameras = r#"[
  {"name": "front", "eye": [0, 1, 6], "target": [0, 0, 0], "yfov": 0.7},
  {"name": "plan", "eye": [0, 8, 0], "target": [0, 0, 0], "up": [0, 0, -1], "ymag": 3, "zfar": 20}
]"#;
    std::fs::write(dir.join("cameras.json"), cameras).unwrap();
    std::fs::write(dir.join("dataset.json"), dataset_cameras()).unwrap();
    std::fs::write(dir.join("labels.json"), dataset_labels()).unwrap();
    std::fs::write(dir.join("lens.json"), dataset_lens()).unwrap();
    let gradient = image::RgbaImage::from_fn(16, 8, |x, y| image::Rgba([x as u8 * 16, y as u8 * 32, 128, 255]));
    gradient.save(dir.join("A.png")).unwrap();
    gradient.save(dir.join("B.png")).unwrap();
    dir
}

/// The `dataset.json` of docs/datasets.md: its first ```json block.
fn dataset_cameras() -> String {
    let guide = std::fs::read_to_string(root().join("docs/datasets.md")).unwrap();
    let (_, block) = guide.split_once("```json\n").expect("docs/datasets.md has a JSON example");
    block.split_once("```").expect("the JSON example ends").0.to_string()
}

/// The `labels.json` of docs/datasets.md: the first ```json block of its "Labels" section.
fn dataset_labels() -> String {
    let guide = std::fs::read_to_string(root().join("docs/datasets.md")).unwrap();
    let (_, section) = guide.split_once("\n## Labels").expect("docs/datasets.md has a Labels section");
    let (_, block) = section.split_once("```json\n").expect("the Labels section has a JSON example");
    block.split_once("```").expect("the JSON example ends").0.to_string()
}

/// The `lens.json` of docs/datasets.md: the first ```json block of its "Lens distortion" section.
fn dataset_lens() -> String {
    let guide = std::fs::read_to_string(root().join("docs/datasets.md")).unwrap();
    let (_, section) =
        guide.split_once("\n## Lens distortion").expect("docs/datasets.md has a Lens distortion section");
    let (_, block) = section.split_once("```json\n").expect("the Lens distortion section has a JSON example");
    block.split_once("```").expect("the JSON example ends").0.to_string()
}

/// Every file under `dir`, relative to it.
fn files_under(dir: &Path) -> BTreeSet<PathBuf> {
    let mut out = BTreeSet::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else {
                out.insert(path.strip_prefix(dir).unwrap().to_path_buf());
            }
        }
    }
    out
}

/// Runs `command` with `sh` in `dir`, with the `halfway` the tests built first on the PATH.
fn run_sh(command: &str, dir: &Path, env: &[(&str, &str)]) -> std::process::Output {
    let bin = Path::new(env!("CARGO_BIN_EXE_halfway")).parent().unwrap();
    let path = format!("{}:{}", bin.display(), std::env::var("PATH").unwrap_or_default());
    let mut sh = Command::new("sh");
    sh.arg("-c").arg(command).current_dir(dir).env("PATH", path);
    for (k, v) in env {
        sh.env(k, v);
    }
    sh.output().expect("run sh")
}

/// The words of a shell command, as `sh` splits them for these examples: quotes removed,
/// `$NAME` and `${NAME}` replaced from `env`, a comment dropped.
fn words(command: &str, env: &[(&str, &str)]) -> Vec<String> {
    let mut command = command.to_string();
    for (k, v) in env {
        command = command.replace(&format!("${{{k}}}"), v).replace(&format!("${k}"), v);
    }
    let (mut out, mut word, mut quote, mut started) = (Vec::new(), String::new(), None, false);
    for c in command.chars() {
        match (quote, c) {
            (None, '#') if !started => break,
            (None, '\'' | '"') => (quote, started) = (Some(c), true),
            (Some(q), _) if c == q => quote = None,
            (None, c) if c.is_whitespace() => {
                if started {
                    out.push(std::mem::take(&mut word));
                }
                started = false;
            }
            _ => (word, started) = (word + &c.to_string(), true),
        }
    }
    if started {
        out.push(word);
    }
    out
}

/// One job of a `halfway render` command: its scene file, view, camera name and files (the
/// picture first), relative to the command's folder.
#[derive(Clone, Debug)]
struct Job {
    scene: PathBuf,
    view: usize,
    camera: String,
    files: Vec<PathBuf>,
}

/// What a `halfway render` command (its words after `render`) writes, relative to `dir`: each
/// job's files (picture, AOVs, sidecar) and the log, worked out from the options as docs/cli.md
/// ("Batches and shards") states them. With `--shard I/N`, the jobs sorted by picture path and cut into N
/// contiguous parts; `whole` ignores the shard.
struct Plan {
    jobs: Vec<Job>,
    log: Option<PathBuf>,
    options: HashMap<String, String>,
    aovs: Vec<String>,
    views: usize,
}

impl Plan {
    fn files(&self) -> BTreeSet<PathBuf> {
        self.jobs.iter().flat_map(|j| &j.files).chain(&self.log).cloned().collect()
    }
}

fn render_plan(args: &[String], dir: &Path, whole: bool) -> Plan {
    const FLAGS: [&str; 8] =
        ["--sidecar", "--objects", "--force", "--replace-lights", "--linear", "--allow-outside", "--quiet", "-q"];
    let (mut scenes, mut options) = (Vec::new(), HashMap::new());
    let mut i = 0;
    while i < args.len() {
        let a = &args[i];
        if FLAGS.contains(&a.as_str()) {
            options.insert(a.clone(), String::new());
        } else if a.starts_with('-') {
            options.insert(a.clone(), args[i + 1].clone());
            i += 1;
        } else {
            scenes.push(a.clone());
        }
        i += 1;
    }
    // Scenes: lists read (paths relative to the list), globs (folder/*.ext) expanded as sh
    // does, sorted.
    let mut files = Vec::new();
    for s in scenes {
        if let Some(list) = s.strip_prefix('@') {
            let text = std::fs::read_to_string(dir.join(list)).unwrap();
            let base = Path::new(list).parent().unwrap_or(Path::new(""));
            files.extend(
                text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).map(|l| base.join(l)),
            );
        } else if let Some((folder, ext)) = s.split_once("/*") {
            let mut found: Vec<PathBuf> = std::fs::read_dir(dir.join(folder))
                .unwrap()
                .map(|e| Path::new(folder).join(e.unwrap().file_name()))
                .filter(|p| p.to_string_lossy().ends_with(ext))
                .collect();
            found.sort();
            files.extend(found);
        } else {
            files.push(PathBuf::from(s));
        }
    }
    // Views: their {camera} names.
    let views: Vec<String> = if let Some(n) = options.get("--views") {
        (0..n.parse::<usize>().unwrap()).map(|i| format!("turntable{i}")).collect()
    } else if let Some(file) = options.get("--cameras") {
        let list: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join(file)).unwrap()).unwrap();
        let names = list.as_array().unwrap().iter().enumerate();
        names.map(|(i, c)| c["name"].as_str().map_or(i.to_string(), str::to_string)).collect()
    } else {
        vec![options.get("--camera").cloned().unwrap_or_else(|| "default".into())]
    };
    let pattern = options.get("-o").or(options.get("--output")).expect("a -o").clone();
    let aovs: Vec<String> = match options.get("--aov").map(String::as_str) {
        None => Vec::new(),
        Some("all") => halfway::Aov::ALL.map(|a| a.name().to_string()).to_vec(),
        Some(list) => list.split(',').map(String::from).collect(),
    };
    let mut jobs = Vec::new();
    for scene in &files {
        let stem = scene.file_stem().unwrap().to_string_lossy();
        for (v, camera) in views.iter().enumerate() {
            let mut color =
                pattern.replace("{scene}", &stem).replace("{camera}", camera).replace("{view}", &v.to_string());
            for width in 1..=12 {
                color = color.replace(&format!("{{view:0{width}}}"), &format!("{v:0width$}"));
            }
            let color = PathBuf::from(color);
            let mut files = vec![color.clone()];
            files.extend(aovs.iter().map(|a| beside(&color, &format!("{a}.exr"))));
            if options.contains_key("--sidecar") {
                files.push(beside(&color, "json"));
            }
            jobs.push(Job { scene: scene.clone(), view: v, camera: camera.clone(), files });
        }
    }
    jobs.sort_by(|a, b| a.files[0].cmp(&b.files[0]));
    if let (Some(shard), false) = (options.get("--shard"), whole) {
        let (i, n) = shard.split_once('/').unwrap();
        let (i, n): (usize, usize) = (i.parse().unwrap(), n.parse().unwrap());
        let len = jobs.len();
        jobs = jobs[i * len / n..(i + 1) * len / n].to_vec();
    }
    let log = options.get("--log").map(PathBuf::from);
    Plan { jobs, log, options, aovs, views: views.len() }
}

/// `<stem>.<suffix>` beside `picture`.
fn beside(picture: &Path, suffix: &str) -> PathBuf {
    picture.with_file_name(format!("{}.{suffix}", picture.file_stem().unwrap().to_string_lossy()))
}

/// The render plan of `words` (a `halfway` command), where it renders files.
fn plan_of(words: &[String], dir: &Path) -> Option<Plan> {
    let help = words.iter().any(|w| w == "--help" || w == "-h");
    (words.get(1).map(String::as_str) == Some("render") && !help).then(|| render_plan(&words[2..], dir, false))
}

/// The files `words` (a `halfway` command) writes, relative to its folder.
fn outputs(words: &[String], dir: &Path) -> BTreeSet<PathBuf> {
    plan_of(words, dir).map_or_else(BTreeSet::new, |p| p.files())
}

/// The share of `values` that differ from the most common one.
fn drawn_share<T: std::hash::Hash + Eq>(values: impl Iterator<Item = T>) -> f64 {
    let mut counts: HashMap<T, usize> = HashMap::new();
    let mut total = 0;
    for v in values {
        *counts.entry(v).or_default() += 1;
        total += 1;
    }
    let most = counts.values().copied().max().unwrap_or(0);
    (total - most) as f64 / total.max(1) as f64
}

/// The channels of an EXR file, by name, and its size.
fn exr_channels(path: &Path) -> (HashMap<String, FlatSamples>, (usize, usize)) {
    let image = read().no_deep_data().largest_resolution_level().all_channels().all_layers().all_attributes();
    let image = image.from_file(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let layer = &image.layer_data[0];
    let size = (layer.size.width(), layer.size.height());
    (layer.channel_data.list.iter().map(|c| (c.name.to_string(), c.sample_data.clone())).collect(), size)
}

fn f32s(samples: &FlatSamples) -> Vec<f32> {
    match samples {
        FlatSamples::F32(v) => v.clone(),
        FlatSamples::F16(v) => v.iter().map(|h| h.to_f32()).collect(),
        FlatSamples::U32(v) => v.iter().map(|&u| u as f32).collect(),
    }
}

/// Asserts that the picture at `path` (PNG or EXR) is not blank: at least [`MIN_DRAWN`] of its
/// pixels differ from the most common one. Its size.
fn assert_drawn_picture(path: &Path, what: &str) -> (usize, usize) {
    let (share, size) = if path.extension().is_some_and(|e| e == "png") {
        let img = image::open(path).unwrap_or_else(|e| panic!("{what}: {}: {e}", path.display())).to_rgba8();
        (drawn_share(img.pixels().map(|p| p.0)), (img.width() as usize, img.height() as usize))
    } else {
        let (channels, size) = exr_channels(path);
        let rgba: Vec<Vec<f32>> = ["R", "G", "B", "A"].iter().map(|c| f32s(&channels[*c])).collect();
        let pixels = (0..size.0 * size.1).map(|i| rgba.iter().map(|c| c[i].to_bits()).collect::<Vec<u32>>());
        (drawn_share(pixels), size)
    };
    assert!(
        share >= MIN_DRAWN,
        "{what}: {} is blank: {:.4}% of its pixels are not the background",
        path.display(),
        100.0 * share
    );
    size
}

/// The matrix `m` (rows of 4) of a sidecar, as f64.
fn rows(m: &serde_json::Value) -> [[f64; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for (r, row) in m.as_array().expect("rows").iter().enumerate() {
        for (c, v) in row.as_array().expect("a row").iter().enumerate() {
            out[r][c] = v.as_f64().expect("a number");
        }
    }
    out
}

fn product(a: &[[f64; 4]; 4], b: &[[f64; 4]; 4]) -> [[f64; 4]; 4] {
    let mut out = [[0.0; 4]; 4];
    for (r, row) in out.iter_mut().enumerate() {
        for (c, x) in row.iter_mut().enumerate() {
            *x = (0..4).map(|k| a[r][k] * b[k][c]).sum();
        }
    }
    out
}

#[track_caller]
fn assert_near(got: f64, want: f64, what: &str) {
    // The sidecar writes f32 values: 0.3 is 0.30000001192092896.
    assert!((got - want).abs() <= 1e-5 * want.abs().max(1.0), "{what}: {got}, the documents say {want}");
}

#[track_caller]
fn assert_matrix(got: &[[f64; 4]; 4], want: &[[f64; 4]; 4], what: &str) {
    for r in 0..4 {
        for c in 0..4 {
            assert_near(got[r][c], want[r][c], &format!("{what}[{r}][{c}]"));
        }
    }
}

/// Checks a job's sidecar against what docs/cli.md states of sidecars and of the options that made
/// it: the picture's size, K from the intrinsics, each matrix the inverse or the OpenCV turn of
/// another, the outputs written, the time, the flows' moments, the `--cameras` entry's K and pose
/// (or eye), the turntable's orbit, and one object per instance.
fn check_sidecar(dir: &Path, plan: &Plan, job: &Job, size: (usize, usize), what: &str) {
    let path = beside(&job.files[0], "json");
    let s: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join(&path)).unwrap()).unwrap();
    let what = format!("{what}: {}", path.display());
    assert_eq!(
        (s["image"]["width"].as_u64(), s["image"]["height"].as_u64()),
        (Some(size.0 as u64), Some(size.1 as u64)),
        "{what}"
    );
    let k = &s["intrinsics"];
    let (fx, fy, cx, cy) =
        (k["fx"].as_f64().unwrap(), k["fy"].as_f64().unwrap(), k["cx"].as_f64().unwrap(), k["cy"].as_f64().unwrap());
    assert_eq!(s["K"], serde_json::json!([[fx, 0.0, cx], [0.0, fy, cy], [0.0, 0.0, 1.0]]), "{what}: K");
    let (world_from_camera, camera_from_world) = (rows(&s["world_from_camera"]), rows(&s["camera_from_world"]));
    let identity = [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    assert_matrix(
        &product(&world_from_camera, &camera_from_world),
        &identity,
        &format!("{what}: world_from_camera · camera_from_world"),
    );
    // OpenCV's camera axes are glTF's with y and z negated.
    let turn = [[1.0, 0.0, 0.0, 0.0], [0.0, -1.0, 0.0, 0.0], [0.0, 0.0, -1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
    let opencv = rows(&s["world_from_camera_opencv"]);
    assert_matrix(&opencv, &product(&world_from_camera, &turn), &format!("{what}: world_from_camera_opencv"));
    assert_matrix(
        &rows(&s["camera_from_world_opencv"]),
        &product(&turn, &camera_from_world),
        &format!("{what}: camera_from_world_opencv"),
    );
    // The outputs: the job's files, by AOV, named relative to the sidecar.
    let name = |p: &Path| p.file_name().unwrap().to_string_lossy().into_owned();
    let mut outputs = serde_json::json!({"color": name(&job.files[0])});
    for aov in &plan.aovs {
        outputs[aov] = name(&beside(&job.files[0], &format!("{aov}.exr"))).into();
    }
    assert_eq!(s["outputs"], outputs, "{what}: outputs");
    let time: f64 = plan.options.get("--time").map_or(0.0, |t| t.parse().unwrap());
    assert_near(s["time"].as_f64().unwrap(), time, &format!("{what}: time"));
    // Flows: dt is one frame at 24 fps; the next moment is view i + 1's camera at t + dt (the
    // last view's own), the previous view i − 1's at t − dt (the first view's own).
    if plan.aovs.iter().any(|a| a.ends_with("flow")) {
        assert!(
            !plan.options.contains_key("--fps") && !plan.options.contains_key("--flow-dt"),
            "{what}: check a dt of its own"
        );
        let dt = 1.0 / 24.0;
        assert_near(s["flow"]["dt"].as_f64().unwrap(), dt, &format!("{what}: flow dt"));
        for (aov, view, t) in [
            ("flow", (job.view + 1).min(plan.views - 1), time + dt),
            ("backward_flow", job.view.saturating_sub(1), time - dt),
        ] {
            if plan.aovs.iter().any(|a| a == aov) {
                assert_eq!(s["flow"][aov]["view"].as_u64(), Some(view as u64), "{what}: {aov}'s view");
                assert_near(s["flow"][aov]["time"].as_f64().unwrap(), t, &format!("{what}: {aov}'s time"));
            }
        }
    }
    // The camera: a --cameras entry's K and pose as given, or its eye; a turntable's orbit.
    let forward = [-world_from_camera[0][2], -world_from_camera[1][2], -world_from_camera[2][2]];
    if let Some(file) = plan.options.get("--cameras") {
        let list: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join(file)).unwrap()).unwrap();
        let entry = list.as_array().unwrap().iter().find(|c| c["name"] == job.camera.as_str()).expect("the entry");
        assert_eq!(s["camera"], job.camera.as_str(), "{what}");
        if entry.get("K").is_some() {
            let given: Vec<Vec<f64>> = serde_json::from_value(entry["K"].clone()).unwrap();
            let got: Vec<Vec<f64>> = serde_json::from_value(s["K"].clone()).unwrap();
            assert_eq!(got, given, "{what}: K is not the one given");
            assert_eq!(s["image"], serde_json::json!({"width": entry["width"], "height": entry["height"]}), "{what}");
        }
        // A lens: the sidecar states the model and every coefficient given (0 where absent).
        let coefficients = ["k1", "k2", "k3", "k4", "p1", "p2"];
        if entry.get("camera_model").is_some() || coefficients.iter().any(|k| entry.get(*k).is_some()) {
            let model = entry.get("camera_model").and_then(|m| m.as_str()).unwrap_or("OPENCV");
            assert_eq!(s["distortion"]["camera_model"], model, "{what}: the lens's model");
            for k in coefficients.iter().filter(|k| entry.get(**k).is_some()) {
                assert_eq!(s["distortion"][*k].as_f64(), entry[*k].as_f64(), "{what}: {k}, the coefficient given");
            }
        } else {
            assert!(s["distortion"].is_null(), "{what}: a pinhole states no lens");
        }
        if let Some(pose) = entry.get("world_from_camera") {
            let key = if entry["convention"] == "opencv" { "world_from_camera_opencv" } else { "world_from_camera" };
            assert_matrix(&rows(&s[key]), &rows(pose), &format!("{what}: {key}, the pose given"));
        }
        if let (Some(eye), Some(target)) = (entry.get("eye"), entry.get("target")) {
            let (eye, target): ([f64; 3], [f64; 3]) =
                (serde_json::from_value(eye.clone()).unwrap(), serde_json::from_value(target.clone()).unwrap());
            let d: Vec<f64> = (0..3).map(|i| target[i] - eye[i]).collect();
            let len = d.iter().map(|x| x * x).sum::<f64>().sqrt();
            for i in 0..3 {
                assert_near(world_from_camera[i][3], eye[i], &format!("{what}: the eye"));
                assert_near(forward[i], d[i] / len, &format!("{what}: the forward axis"));
            }
        }
    } else if let Some(n) = plan.options.get("--views") {
        // docs/cli.md: N views around the scene at the elevation of --orbit (default 35,25: 35° to
        // the right of +Z, 25° up), the first at its azimuth, then every 360/N degrees.
        let (az, el) = plan.options.get("--orbit").map_or((35.0, 25.0), |o| {
            let (a, e) = o.split_once(',').unwrap();
            (a.parse().unwrap(), e.parse().unwrap())
        });
        let step = 360.0 / n.parse::<f64>().unwrap();
        let el_got = (-forward[1]).asin().to_degrees();
        assert_near(el_got, el, &format!("{what}: the elevation"));
        let az_got = (-forward[0]).atan2(-forward[2]).to_degrees();
        let turned = (az_got - az - step * job.view as f64).rem_euclid(360.0);
        let back = (az_got - az + step * job.view as f64).rem_euclid(360.0);
        let off = |d: f64| d.min(360.0 - d);
        assert!(
            off(turned).min(off(back)) < 1e-3,
            "{what}: view {} at azimuth {az_got}°, not {az}° ± {} · {step}°",
            job.view,
            job.view
        );
    }
    if plan.options.contains_key("--objects") {
        let scene = halfway::load_gltf(dir.join(&job.scene), &halfway::ImportOptions::default()).unwrap().scene;
        let ids: Vec<u64> =
            s["objects"].as_array().expect("objects").iter().map(|o| o["id"].as_u64().unwrap()).collect();
        assert_eq!(
            ids,
            (0..scene.instances.len() as u64).collect::<Vec<_>>(),
            "{what}: one object per instance, in id order"
        );
    }
}

/// Checks what the render `plan` wrote in `dir`: every picture drawn; the geometry AOVs drawn
/// where docs/cli.md's table says nothing-drawn is a value of its own; the four terms summing to an
/// EXR picture at 0 EV; sidecars; a log line per job.
fn check_render(dir: &Path, plan: &Plan, what: &str) {
    for job in &plan.jobs {
        let size = assert_drawn_picture(&dir.join(&job.files[0]), what);
        let mut terms = Vec::new();
        for aov in &plan.aovs {
            let path = dir.join(beside(&job.files[0], &format!("{aov}.exr")));
            let (channels, aov_size) = exr_channels(&path);
            assert_eq!(aov_size, size, "{what}: {}", path.display());
            if aov == "amodal" {
                // A channel per object, each a mask: 1 or 0 at every pixel.
                assert!(
                    !channels.is_empty() && channels.keys().all(|k| k.starts_with("object.")),
                    "{what}: {}",
                    path.display()
                );
                for c in channels.values() {
                    assert!(f32s(c).iter().all(|&v| v == 0.0 || v == 1.0), "{what}: {} is no mask", path.display());
                }
                continue;
            }
            let pixels = size.0 * size.1;
            let nothing = |v: &[f32]| match aov.as_str() {
                "depth" => v[0] == f32::INFINITY,
                "instance" | "material" => v[0] == u32::MAX as f32,
                _ => v.iter().all(|&x| x == 0.0),
            };
            let names: Vec<&str> = match aov.as_str() {
                "depth" | "distance" => vec!["Z"],
                "class" => vec!["class"],
                "instance" | "material" => vec!["id"],
                "flow" | "backward_flow" => vec!["R", "G"],
                "shadow" => vec!["Y"],
                _ => vec!["R", "G", "B"],
            };
            let values: Vec<Vec<f32>> = names.iter().map(|n| f32s(&channels[*n])).collect();
            let at = |i: usize| values.iter().map(|c| c[i]).collect::<Vec<f32>>();
            if ["depth", "normal", "position", "instance", "material"].contains(&aov.as_str()) {
                let drawn = (0..pixels).filter(|&i| !nothing(&at(i))).count() as f64 / pixels as f64;
                assert!(drawn >= MIN_DRAWN, "{what}: {} is blank ({:.4}% drawn)", path.display(), 100.0 * drawn);
            }
            if aov == "shadow" {
                // A share of light: 1 where nothing casts, never outside [0, 1].
                assert!(values[0].iter().all(|v| (0.0..=1.0).contains(v)), "{what}: {} is no share", path.display());
            }
            if ["emissive", "ambient", "diffuse", "specular"].contains(&aov.as_str()) {
                terms.push(values);
            }
        }
        // docs/cli.md: the terms' sum is the linear picture (an EXR at 0 EV, no tone map, a
        // transparent background) within float rounding.
        let plain = ["--exposure", "--tonemap", "--background"].iter().all(|o| !plan.options.contains_key(*o));
        if terms.len() == 4 && plain && job.files[0].extension().is_some_and(|e| e == "exr") {
            let (channels, _) = exr_channels(&dir.join(&job.files[0]));
            for (c, name) in ["R", "G", "B"].iter().enumerate() {
                let picture = f32s(&channels[*name]);
                for (i, p) in picture.iter().enumerate() {
                    let sum: f32 = terms.iter().map(|t| t[c][i]).sum();
                    assert!(
                        (p - sum).abs() <= 1e-5 * p.abs().max(1.0),
                        "{what}: {}: the terms sum to {sum}, the picture is {p}",
                        job.files[0].display()
                    );
                }
            }
        }
        if plan.options.contains_key("--sidecar") {
            check_sidecar(dir, plan, job, size, what);
        }
    }
    if let Some(log) = &plan.log {
        let text = std::fs::read_to_string(dir.join(log)).unwrap();
        let lines: Vec<serde_json::Value> = text.lines().map(|l| serde_json::from_str(l).unwrap()).collect();
        assert_eq!(lines.len(), plan.jobs.len(), "{what}: {} holds a line per job", log.display());
        let mut named = BTreeSet::new();
        for line in &lines {
            assert_eq!(line["status"], "rendered", "{what}: {line}");
            named.extend(serde_json::from_value::<Vec<PathBuf>>(line["outputs"].clone()).unwrap());
        }
        let files: BTreeSet<PathBuf> = plan.jobs.iter().flat_map(|j| j.files.iter().cloned()).collect();
        assert_eq!(named, files, "{what}: the outputs {} names", log.display());
    }
}

/// Checks what a command that writes no file printed: help its usage, `compare` its verdict,
/// `probe` a surface whose terms sum to the value drawn.
fn check_printed(words: &[String], stdout: &str, what: &str) {
    let number = |s: &str| s.trim().parse::<f64>().unwrap_or_else(|_| panic!("{what}: {s:?} in:\n{stdout}"));
    let triple = |line: &str| -> Vec<f64> {
        let inner = line.rsplit_once('(').unwrap().1.split_once(')').unwrap().0;
        inner.split(',').map(number).collect()
    };
    match words.get(1).map(String::as_str) {
        _ if words.iter().any(|w| w == "--help" || w == "-h") => {
            // `halfway SUB --help` prints SUB's usage, `halfway --help` the program's.
            let sub = words.iter().skip(1).find(|w| !w.starts_with('-')).map_or("", String::as_str);
            assert!(stdout.contains(&format!("Usage: halfway {sub}")), "{what} printed:\n{stdout}")
        }
        Some("compare") => assert!(stdout.starts_with("pass: max error 0,"), "{what} printed:\n{stdout}"),
        Some("probe") => {
            // docs/cli.md: the surface hit, the terms, and their sum next to the value drawn.
            assert!(
                stdout.starts_with("pixel ") && stdout.contains("\nsurface: instance "),
                "{what} printed:\n{stdout}"
            );
            let line = |start: &str| {
                stdout.lines().find(|l| l.starts_with(start)).unwrap_or_else(|| panic!("{what}: no {start:?}"))
            };
            let (sum, drawn) = (triple(line("sum I")), triple(line("rendered (")));
            for c in 0..3 {
                assert!((sum[c] - drawn[c]).abs() <= 1e-4 && sum[c] > 0.0, "{what}: the sum {sum:?} against {drawn:?}");
            }
        }
        Some("render") => {}
        _ => assert!(!stdout.trim().is_empty(), "{what} printed nothing"),
    }
}

/// Runs `command` (bound) with `sh` in `folder` and checks that it wrote exactly what `says` (a
/// `halfway` command; `command` itself by default) names, and what those files hold; the files
/// written.
fn run_and_check(command: &str, folder: &Path, env: &[(&str, &str)], says: Option<&str>) -> BTreeSet<PathBuf> {
    let says = says.unwrap_or(command);
    let before = files_under(folder);
    let run = run_sh(command, folder, env);
    assert!(run.status.success(), "`{command}` exited with {}:\n{}", run.status, String::from_utf8_lossy(&run.stderr));
    let written: BTreeSet<PathBuf> = files_under(folder).difference(&before).cloned().collect();
    let said = words(says, env);
    // A --dataset's files are read back by what they say they hold (check_dataset); the rest
    // are the plan's.
    let dataset = plan_of(&said, folder).and_then(|p| p.options.get("--dataset").cloned());
    let (in_dataset, written): (BTreeSet<PathBuf>, BTreeSet<PathBuf>) = written
        .into_iter()
        .partition(|f| dataset.as_ref().is_some_and(|d| f.starts_with(d.split_once(':').unwrap().1)));
    if let (Some(dataset), Some(plan)) = (&dataset, plan_of(&said, folder)) {
        check_dataset(folder, dataset, &plan, &in_dataset, command);
    }
    assert_eq!(written, outputs(&said, folder), "`{command}` wrote other files than it says");
    match plan_of(&said, folder) {
        Some(plan) => check_render(folder, &plan, command),
        None => check_printed(&said, &String::from_utf8_lossy(&run.stdout), command),
    }
    written
}

/// Reads back the dataset `FORMAT:PATH` that `plan` wrote (`written`, relative to `dir`): the
/// files its JSON says it holds are exactly those written, one image per view, and each picture
/// it names exists.
fn check_dataset(dir: &Path, dataset: &str, plan: &Plan, written: &BTreeSet<PathBuf>, what: &str) {
    let (format, path) = dataset.split_once(':').unwrap();
    let path = PathBuf::from(path);
    let json = |p: &Path| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(dir.join(p)).unwrap_or_else(|e| panic!("{what}: {}: {e}", p.display())))
            .unwrap()
    };
    let views = plan.jobs.len();
    let mut said = BTreeSet::new();
    match format {
        "bop" => {
            let scene = path.join("000000");
            let (camera, gt, info) = (
                json(&scene.join("scene_camera.json")),
                json(&scene.join("scene_gt.json")),
                json(&scene.join("scene_gt_info.json")),
            );
            assert_eq!(camera.as_object().unwrap().len(), views, "{what}: scene_camera.json");
            for i in 0..views {
                let (gts, infos) = (gt[i.to_string()].as_array().unwrap(), info[i.to_string()].as_array().unwrap());
                assert_eq!(gts.len(), infos.len(), "{what}: scene_gt and scene_gt_info of image {i}");
                assert!(camera[i.to_string()]["cam_K"].as_array().is_some_and(|k| k.len() == 9), "{what}: cam_K");
                said.insert(scene.join(format!("rgb/{i:06}.png")));
                said.insert(scene.join(format!("depth/{i:06}.png")));
                for (g, inf) in gts.iter().zip(infos) {
                    assert!(g["obj_id"].as_u64().is_some_and(|id| id >= 1), "{what}: obj_id");
                    let f = inf["visib_fract"].as_f64().unwrap();
                    assert!((0.0..=1.0).contains(&f), "{what}: visib_fract {f}");
                }
                for gt_id in 0..gts.len() {
                    said.insert(scene.join(format!("mask/{i:06}_{gt_id:06}.png")));
                    said.insert(scene.join(format!("mask_visib/{i:06}_{gt_id:06}.png")));
                }
            }
            said.extend(["scene_camera.json", "scene_gt.json", "scene_gt_info.json"].map(|f| scene.join(f)));
        }
        "coco" => {
            let coco = json(&path);
            let images = coco["images"].as_array().unwrap();
            assert_eq!(images.len(), views, "{what}: the COCO file's images");
            let folder = path.parent().unwrap();
            for image in images {
                let picture = folder.join(image["file_name"].as_str().unwrap());
                assert!(dir.join(&picture).is_file(), "{what}: {} is no picture", picture.display());
            }
            assert!(!coco["annotations"].as_array().unwrap().is_empty(), "{what}: no annotation");
            said.insert(path.clone());
        }
        "nerf" => {
            let t = json(&path.join("transforms.json"));
            let frames = t["frames"].as_array().unwrap();
            assert_eq!(frames.len(), views, "{what}: transforms.json's frames");
            // Each frame's lens (its own, or the file's shared one) is its cameras entry's.
            let entries: Vec<serde_json::Value> = plan
                .options
                .get("--cameras")
                .map_or_else(Vec::new, |file| json(Path::new(file)).as_array().expect("a list of cameras").clone());
            for (f, job) in frames.iter().zip(&plan.jobs).filter(|_| !entries.is_empty()) {
                let entry = entries.iter().find(|c| c["name"] == job.camera.as_str()).expect("the entry");
                let stated = |k: &str| f.get(k).or_else(|| t.get(k)).cloned().unwrap_or_default();
                let model = entry.get("camera_model").and_then(|m| m.as_str()).unwrap_or("OPENCV");
                assert_eq!(stated("camera_model"), model, "{what}: {}'s camera_model", job.camera);
                for k in ["k1", "k2", "k3", "k4", "p1", "p2"].iter().filter(|k| entry.get(**k).is_some()) {
                    assert_eq!(stated(k).as_f64(), entry[*k].as_f64(), "{what}: {}'s {k}", job.camera);
                }
            }
            for f in frames {
                let picture = path.join(f["file_path"].as_str().unwrap());
                assert!(dir.join(&picture).is_file(), "{what}: {} is no picture", picture.display());
                if let Some(depth) = f["depth_file_path"].as_str() {
                    said.insert(path.join(depth));
                }
            }
            said.insert(path.join("transforms.json"));
        }
        _ => panic!("{what}: --dataset {dataset}"),
    }
    // Lexically, as written: `a/../b` is not `b` for a set of paths.
    let normal = |p: &PathBuf| -> PathBuf {
        let mut out = PathBuf::new();
        for c in p.components() {
            match c {
                std::path::Component::ParentDir => {
                    out.pop();
                }
                c => out.push(c),
            }
        }
        out
    };
    let said: BTreeSet<PathBuf> = said.iter().map(normal).collect();
    assert_eq!(*written, said, "{what}: the dataset wrote other files than it says it holds");
}

#[test]
fn every_halfway_command_of_the_documents_runs_as_typed() {
    let all = all_commands();
    let mut marked: Vec<(String, String)> = all
        .iter()
        .filter_map(|(_, f)| match &f.kind {
            Kind::NotRun(why) => Some((why.clone(), f.text.split(' ').take(2).collect::<Vec<_>>().join(" "))),
            _ => None,
        })
        .collect();
    marked.sort();
    let listed: Vec<(String, String)> = NOT_RUN.iter().map(|(w, c)| (w.to_string(), c.to_string())).collect();
    assert_eq!(marked, listed, "the documents mark other commands `not run` than NOT_RUN lists");
    // A subcommand's name is one only if the command line refuses it bare, for want of its
    // arguments; any other two-word span is a command like the rest.
    let mut names = BTreeSet::new();
    let mut commands: Vec<(String, Found)> = Vec::new();
    for (doc, f) in all {
        match f.kind {
            Kind::Name if !names.contains(&f.text) => {
                let run = run_sh(&f.text, &root().join("target"), &[]);
                let err = String::from_utf8_lossy(&run.stderr);
                if run.status.code() == Some(2) && err.contains("required arguments were not provided") {
                    names.insert(f.text.clone());
                } else {
                    commands.push((doc, f));
                }
            }
            Kind::Command => commands.push((doc, f)),
            _ => {}
        }
    }
    let mut ran = 0;
    for (i, (doc, f)) in commands.iter().enumerate() {
        let Some(bound) = bind(&f.text) else {
            common::skip(format!("{doc}:{}: a Khronos sample it names is absent: {}", f.line, f.text));
            continue;
        };
        let folder = fixture(&format!("doc-{i}"));
        run_and_check(&bound, &folder, &[], None);
        std::fs::remove_dir_all(&folder).unwrap();
        ran += 1;
    }
    eprintln!("{ran} commands of {} run, {} marked not run, names: {names:?}", commands.len(), marked.len());
}

/// The `halfway` command of a shell script (continuation lines joined).
fn script_command(script: &str) -> String {
    let joined = script.replace("\\\n", " ");
    let line = joined.lines().map(str::trim).find(|l| l.starts_with("halfway ")).expect("a halfway command");
    line.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// The `halfway` command of the Kubernetes Job: its container's `args`, a folded (`>-`) block.
fn k8s_command(yaml: &str) -> String {
    let mut lines = yaml.lines().skip_while(|l| l.trim() != "- >-").skip(1);
    let first = lines.next().expect("the args block");
    let indent = first.len() - first.trim_start().len();
    let mut words = vec![first.trim().to_string()];
    words.extend(
        lines
            .take_while(|l| l.len() - l.trim_start().len() >= indent && !l.trim().is_empty())
            .map(|l| l.trim().to_string()),
    );
    words.join(" ")
}

/// Runs shards 0 and 1 of a 16-way sharded batch (`run` checks each against its own part) in
/// one folder, as a cluster's shared volume, and checks that together they wrote exactly the
/// first two sixteenths of the whole batch, sorted by picture path, and a log each.
fn two_shards(what: &str, command: &str, index: &str, run: impl Fn(&Path, &str) -> BTreeSet<PathBuf>) {
    let folder = fixture(what);
    let first = run(&folder, "0");
    let second = run(&folder, "1");
    assert!(first.is_disjoint(&second), "{what}: two shards wrote the same files");
    let whole = render_plan(&words(command, &[(index, "0")])[2..], &folder, true);
    let len = whole.jobs.len();
    let expected: BTreeSet<PathBuf> = whole.jobs[..2 * len / 16].iter().flat_map(|j| &j.files).cloned().collect();
    let written: BTreeSet<PathBuf> =
        first.union(&second).filter(|p| p.extension().is_none_or(|e| e != "jsonl")).cloned().collect();
    assert!(!expected.is_empty(), "{what}: the batch has fewer than 8 jobs");
    assert_eq!(written, expected, "{what}: shards 0 and 1 together");
    for (i, shard) in [("0", &first), ("1", &second)] {
        let log = render_plan(&words(command, &[(index, i)])[2..], &folder, false).log.expect("a --log");
        assert!(shard.contains(&log), "{what}: shard {i} wrote no {}", log.display());
    }
    std::fs::remove_dir_all(&folder).unwrap();
}

#[test]
fn the_slurm_array_renders_its_shards() {
    let script = root().join("examples/pipelines/slurm.sbatch");
    let command = script_command(&std::fs::read_to_string(&script).unwrap());
    assert!(command.contains("--shard \"${SLURM_ARRAY_TASK_ID}/16\""), "{command}");
    // The script as Slurm runs it: bash, the array task's index set, in a folder where
    // `mkdir -p logs` was run before `sbatch` (Slurm's own --output is there).
    two_shards("slurm", &command, "SLURM_ARRAY_TASK_ID", |folder, task| {
        std::fs::create_dir_all(folder.join("logs")).unwrap();
        let env = [("SLURM_ARRAY_TASK_ID", task)];
        run_and_check(&format!("bash {}", script.display()), folder, &env, Some(&command))
    });
}

#[test]
fn the_kubernetes_indexed_job_renders_its_shards() {
    let yaml = std::fs::read_to_string(root().join("examples/pipelines/k8s-indexed-job.yaml")).unwrap();
    let command = k8s_command(&yaml);
    assert!(
        command.starts_with("halfway render ") && command.contains("--shard \"${JOB_COMPLETION_INDEX}/16\""),
        "{command}"
    );
    // The pod runs `/bin/sh -c ARGS` in /data, the shared volume, where no folder was made.
    two_shards("k8s", &command, "JOB_COMPLETION_INDEX", |folder, index| {
        run_and_check(&command, folder, &[("JOB_COMPLETION_INDEX", index)], None)
    });
}

#[test]
fn the_reader_finds_every_command_and_each_marker() {
    let doc = "\
Run `halfway render model.glb -o out.png`, or `halfway render --help`; `halfway info` names one.
A span over lines: `halfway render
model.glb -o x.png`, and a fragment, `halfway render --orbit`<!-- not run: a fragment -->.

```sh
# a comment
halfway render model.glb -o out.png \\
    --light point:at=0,1,2
cargo test
```
```text
halfway render SCENE...
```
~~~console
$ halfway adapters
~~~

<!-- not run: the synopsis -->
````
halfway probe SCENE --pixel X,Y
halfway info SCENE
````
```python
import halfway
r = halfway.Renderer()
```
";
    let found = commands_of("doc.md", doc);
    let got: Vec<(usize, &str, Kind)> = found.iter().map(|f| (f.line, f.text.as_str(), f.kind.clone())).collect();
    let run = Kind::Command;
    let not_run = Kind::NotRun("the synopsis".into());
    assert_eq!(
        got,
        [
            (1, "halfway render model.glb -o out.png", run.clone()),
            (1, "halfway render --help", run.clone()),
            (1, "halfway info", Kind::Name),
            (2, "halfway render model.glb -o x.png", run.clone()),
            (3, "halfway render --orbit", Kind::NotRun("a fragment".into())),
            (7, "halfway render model.glb -o out.png --light point:at=0,1,2", run.clone()),
            (12, "halfway render SCENE...", run.clone()),
            (15, "halfway adapters", run.clone()),
            (20, "halfway probe SCENE --pixel X,Y", not_run.clone()),
            (21, "halfway info SCENE", not_run),
        ]
    );
    let mut lines = plain_scan(doc);
    lines.sort();
    assert_eq!(lines, found.iter().map(|f| f.line).collect::<Vec<_>>(), "the plain scan agrees");
    assert_eq!(bind(&found[5].text).unwrap(), "halfway render assets/spheres.gltf -o out.png --light point:at=0,1,2");
    let w = words("halfway render @s.txt -o 'out/{scene}_{view:03}.png' --shard \"${I}/16\" # four", &[("I", "3")]);
    assert_eq!(w, ["halfway", "render", "@s.txt", "-o", "out/{scene}_{view:03}.png", "--shard", "3/16"]);
    // What the reader refuses: a command it cannot run as typed, and markers that mark nothing.
    for (what, bad) in [
        ("a command mid-line", "```sh\ncd out && halfway render x.glb -o y.png\n```\n"),
        ("a commented-out command", "```sh\n# halfway render x.glb -o y.png\n```\n"),
        ("a command mid-span", "Try `time halfway render x.glb -o y.png`.\n"),
        ("a block marker before prose", "<!-- not run: x -->\nSome text.\n"),
        ("a block marker before a block of no command", "<!-- not run: x -->\n```sh\nls\n```\n"),
        ("a span marker after no span", "Text <!-- not run: x --> here.\n"),
        ("a span marker after a span of no command", "`ls`<!-- not run: x -->\n"),
    ] {
        let caught = std::panic::catch_unwind(|| commands_of("doc.md", bad)).is_err();
        assert!(caught, "{what} was read without an error");
    }
    // A command in prose, outside code, is found by the plain scan alone: that is a failure of
    // all_commands (the two differ).
    let prose = "Then run halfway render x.glb -o y.png by hand.\n";
    assert_eq!((commands_of("doc.md", prose).len(), plain_scan(prose)), (0, vec![1]));
}

#[test]
fn the_checks_of_the_files_catch_a_blank_picture_and_a_wrong_sidecar() {
    // Made with the command of docs/datasets.md, then broken on purpose.
    let folder = fixture("doc-mutations");
    let command = "halfway render assets/spheres.gltf -o 'out/{camera}.png' --cameras dataset.json --aov depth,instance --sidecar --objects --samples 1";
    run_and_check(command, &folder, &[], None);
    let plan = plan_of(&words(command, &[]), &folder).unwrap();
    let check = || std::panic::catch_unwind(|| check_render(&folder, &plan, "mutated")).err();
    let message = |e: Box<dyn std::any::Any + Send>| e.downcast_ref::<String>().cloned().unwrap_or_default();
    let picture = folder.join("out/cam0.png");
    let sidecar = folder.join("out/cam0.json");
    let (png, json) = (std::fs::read(&picture).unwrap(), std::fs::read(&sidecar).unwrap());
    // A blank picture: one color.
    image::RgbaImage::from_pixel(640, 480, image::Rgba([0, 0, 0, 0])).save(&picture).unwrap();
    assert!(check().map(message).is_some_and(|m| m.contains("is blank")), "a blank PNG passed");
    std::fs::write(&picture, &png).unwrap();
    // A wrong K, and a pose not the one given.
    let mut s: serde_json::Value = serde_json::from_slice(&json).unwrap();
    s["K"][0][0] = 601.0.into();
    s["intrinsics"]["fx"] = 601.0.into();
    std::fs::write(&sidecar, s.to_string()).unwrap();
    assert!(check().map(message).is_some_and(|m| m.contains("K is not the one given")), "a wrong K passed");
    // The camera 0.1 m higher, all four matrices alike.
    let mut s: serde_json::Value = serde_json::from_slice(&json).unwrap();
    s["world_from_camera"][1][3] = 0.4.into();
    s["world_from_camera_opencv"][1][3] = 0.4.into();
    s["camera_from_world"][1][3] = (-0.4).into();
    s["camera_from_world_opencv"][1][3] = 0.4.into();
    std::fs::write(&sidecar, s.to_string()).unwrap();
    assert!(check().map(message).is_some_and(|m| m.contains("the pose given")), "a wrong pose passed");
    std::fs::write(&sidecar, &json).unwrap();
    assert!(check().is_none(), "the files as written pass");
    std::fs::remove_dir_all(&folder).unwrap();
}

/// The text of `markdown` outside its fenced code blocks, line by line (a fenced line is empty),
/// and with its inline code spans blanked where `spans` is false.
fn prose(markdown: &str, spans: bool) -> Vec<String> {
    let mut out = Vec::new();
    let mut open: Option<(char, usize)> = None;
    for line in markdown.lines() {
        match (open, fence(line)) {
            (None, Some(f)) => {
                open = Some(f);
                out.push(String::new());
            }
            (Some((c, n)), Some((e, l))) if e == c && l >= n && line.trim().chars().all(|x| x == c) => {
                open = None;
                out.push(String::new());
            }
            (Some(_), _) => out.push(String::new()),
            (None, None) if spans => out.push(line.to_string()),
            (None, None) => out.push(line.split('`').step_by(2).collect::<Vec<_>>().join("``")),
        }
    }
    out
}

/// The inline code spans of `markdown` (outside fenced blocks), with their lines.
fn code_spans(markdown: &str) -> Vec<(usize, String)> {
    let lines = prose(markdown, true);
    let mut found = Vec::new();
    for (i, line) in lines.iter().enumerate() {
        found.extend(line.split('`').skip(1).step_by(2).map(|s| (i + 1, s.to_string())));
    }
    found
}

/// The anchors of a Markdown file's headings, as GitHub makes them (lower case; letters, digits,
/// `-` and `_` kept, spaces to `-`, the rest dropped), and of its `<a id="…">` tags.
fn anchors(markdown: &str) -> BTreeSet<String> {
    let mut out = BTreeSet::new();
    for line in prose(markdown, true) {
        if let Some(heading) = line.strip_prefix('#').map(|h| h.trim_start_matches('#')) {
            let slug: String = heading
                .trim()
                .to_lowercase()
                .chars()
                .filter(|c| c.is_alphanumeric() || matches!(c, ' ' | '-' | '_'))
                .map(|c| if c == ' ' { '-' } else { c })
                .collect();
            out.insert(slug);
        }
        for (i, _) in line.match_indices("<a id=\"") {
            out.extend(line[i + 7..].split_once('"').map(|(id, _)| id.to_string()));
        }
    }
    out
}

#[test]
fn every_link_of_the_documents_resolves() {
    // A fresh clone reads the documents whole: each relative link reaches a file of the
    // checkout, and each #anchor a heading of the page it names.
    let mut links = 0;
    for doc in documents() {
        let text = std::fs::read_to_string(root().join(&doc)).unwrap();
        for (n, line) in prose(&text, false).iter().enumerate() {
            for (i, _) in line.match_indices("](") {
                let target = line[i + 2..].split_once(')').map_or("", |(t, _)| t);
                if target.starts_with("http://") || target.starts_with("https://") || target.starts_with("mailto:") {
                    continue;
                }
                let (path, anchor) = target.split_once('#').unwrap_or((target, ""));
                let file = if path.is_empty() { root().join(&doc) } else { root().join(&doc).with_file_name(path) };
                let at = format!("{}:{}: ({target})", doc.display(), n + 1);
                assert!(file.exists(), "{at}: {} does not exist", file.display());
                if !anchor.is_empty() {
                    let page = std::fs::read_to_string(&file).unwrap();
                    assert!(anchors(&page).contains(anchor), "{at}: no heading #{anchor} in {}", file.display());
                }
                links += 1;
            }
        }
    }
    assert!(links > 50, "only {links} links read: the reader is broken");
}

#[test]
fn every_test_the_documents_name_exists() {
    // docs/shading.md names, for each rule, the test that holds it as `FILE::TEST`; so may any
    // document. Each must be a #[test] function of that file.
    let mut named = 0;
    for doc in documents() {
        let text = std::fs::read_to_string(root().join(&doc)).unwrap();
        for (line, span) in code_spans(&text) {
            let Some((file, test)) = span.split_once(".rs::") else { continue };
            let at = format!("{}:{line}: `{span}`", doc.display());
            let plain = |s: &str, extra: &str| {
                !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || extra.contains(c))
            };
            assert!(plain(file, "_/-") && plain(test, "_"), "{at}: not a FILE::TEST of the checkout");
            let source = std::fs::read_to_string(root().join(format!("{file}.rs")))
                .unwrap_or_else(|e| panic!("{at}: {file}.rs: {e}"));
            let def = source.find(&format!("fn {test}(")).unwrap_or_else(|| panic!("{at}: no fn {test} in {file}.rs"));
            let before: Vec<&str> = source[..def].lines().rev().take(4).collect();
            assert!(before.iter().any(|l| l.trim() == "#[test]"), "{at}: fn {test} is not a #[test]");
            named += 1;
        }
    }
    assert!(named >= 60, "only {named} tests named: docs/shading.md names the test of each rule");
}

#[test]
fn every_rust_example_of_the_guides_is_a_doctest() {
    // README's are (src/lib.rs includes it); so is each guide's with a Rust block.
    let lib = std::fs::read_to_string(root().join("src/lib.rs")).unwrap();
    for doc in documents() {
        let text = std::fs::read_to_string(root().join(&doc)).unwrap();
        if text.lines().any(|l| l.trim_start().starts_with("```rust")) {
            let include = format!("#[doc = include_str!(\"../{}\")]", doc.display());
            assert!(
                lib.contains(&include),
                "{}: its Rust examples are no doctest; src/lib.rs needs {include}",
                doc.display()
            );
        }
    }
}

#[test]
fn the_sample_list_is_what_shared_holds() {
    // tests/data/khronos-samples.txt names the files the tests read from a copy of
    // glTF-Sample-Assets (HALFWAY_GLTF_SAMPLES): those of ../shared/gltf-samples, no more, no less.
    let shared = root().join("../shared/gltf-samples");
    if !shared.is_dir() {
        common::skip(format!("{} is missing: the list cannot be compared with it", shared.display()));
        return;
    }
    let mut found: Vec<String> = (common::gltf_files_under(&shared).iter())
        .map(|path| path.strip_prefix(&shared).unwrap().to_string_lossy().into_owned())
        .collect();
    found.sort();
    let mut listed: Vec<String> = common::listed_samples().into_iter().map(String::from).collect();
    listed.sort();
    assert_eq!(listed, found, "tests/data/khronos-samples.txt (left) is not ../shared/gltf-samples (right)");
}

#[test]
fn the_samples_variable_finds_a_copy_laid_out_as_sample_assets() {
    // README's way to the samples where ../shared is absent: the variable, and the command that
    // fetches the repository it names.
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let clone = "git clone --depth 1 https://github.com/KhronosGroup/glTF-Sample-Assets.git";
    assert!(readme.contains(common::SAMPLES_VAR) && readme.contains(clone), "README states the variable and {clone}");
    // A copy with one model, in Sample-Assets' layout (Models/<Name>/glTF/…) and in
    // ../shared's (<Name>/glTF/…): a process with the variable set finds it there.
    for (layout, inside) in [("sample-assets", "Models"), ("flat", "")] {
        let dir = temp_dir(&format!("samples-{layout}"));
        let file = dir.join(inside).join("Box/glTF/Box.gltf");
        std::fs::create_dir_all(file.parent().unwrap()).unwrap();
        std::fs::copy(root().join("assets/spheres.gltf"), &file).unwrap();
        let run = Command::new(std::env::current_exe().unwrap())
            .args(["--ignored", "--exact", "samples_from_the_variable", "--nocapture"])
            .env(common::SAMPLES_VAR, &dir)
            .env("HALFWAY_EXPECTED_SAMPLE", &file)
            .env_remove("CI")
            .output()
            .unwrap();
        let (stdout, stderr) = (String::from_utf8_lossy(&run.stdout), String::from_utf8_lossy(&run.stderr));
        assert!(run.status.success() && stdout.contains("1 passed"), "{layout}:\n{stdout}\n{stderr}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
#[ignore = "run in a process of its own by the_samples_variable_finds_a_copy_laid_out_as_sample_assets"]
fn samples_from_the_variable() {
    let expected = PathBuf::from(std::env::var_os("HALFWAY_EXPECTED_SAMPLE").expect("HALFWAY_EXPECTED_SAMPLE"));
    assert_eq!(common::sample_path("Box/glTF/Box.gltf"), Some(expected.clone()));
    // A model the copy lacks is skipped (said so), not a path to nothing.
    assert_eq!(common::sample_path("Fox/glTF/Fox.gltf"), None);
    // What the tests walk: the listed files the copy has, here Box alone.
    assert_eq!(common::sample_files(), vec![expected.clone()]);
    assert_eq!(common::sample_relative(&expected), Some(PathBuf::from("Box/glTF/Box.gltf")));
    // The models waiting to join the set come from the same copy.
    assert_eq!(common::shared_path("gltf-samples-pending", "Box/glTF/Box.gltf"), Some(expected));
}
