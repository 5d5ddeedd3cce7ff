//! What the documents say, runs: every `halfway` command of README.md's shell examples, as
//! typed, in a fresh folder with its placeholders (`model.glb`, `scenes.txt`, …) bound to the
//! bundled assets, and the Slurm and Kubernetes examples of `examples/pipelines/` as their
//! schedulers run them, two shards each. Each must exit 0 and write exactly the files it says:
//! the pictures, AOVs, sidecars and log its options name, and nothing else. A document that
//! changes without its example still running fails here.

mod common;

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::process::Command;

use common::gltf_files::temp_dir;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The commands of `markdown`'s ```sh blocks that start with `halfway`, continuation lines
/// joined.
fn halfway_commands(markdown: &str) -> Vec<String> {
    let mut commands = Vec::new();
    let mut in_sh = false;
    let mut pending = String::new();
    for line in markdown.lines() {
        if let Some(info) = line.strip_prefix("```") {
            in_sh = !in_sh && info.trim() == "sh";
            continue;
        }
        if !in_sh {
            continue;
        }
        let line = line.trim();
        if let Some(start) = line.strip_suffix('\\') {
            pending.push_str(start);
            continue;
        }
        let command = std::mem::take(&mut pending) + line;
        if command.starts_with("halfway ") {
            commands.push(command);
        }
    }
    commands
}

/// The placeholders of README's examples and what they stand for: bundled assets, or Khronos
/// samples (`None`: absent on this machine).
fn bindings() -> Vec<(&'static str, Option<String>)> {
    let sample = |path: &str| common::sample_path(path).map(|p| p.display().to_string());
    vec![
        ("models/*.glb", Some("assets/*.gltf".into())),
        ("model.glb", Some("assets/spheres.gltf".into())),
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
/// file (the `@scenes.txt` and `cameras.json` of the examples), and the `dataset.json` of
/// README's "Datasets".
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
    std::fs::write(dir.join("dataset.json"), readme_dataset_cameras()).unwrap();
    dir
}

/// The `dataset.json` of README's "Datasets": the first ```json block after that heading.
fn readme_dataset_cameras() -> String {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let (_, after) = readme.split_once("### Datasets").expect("README has a Datasets section");
    let (_, block) = after.split_once("```json\n").expect("Datasets has a JSON example");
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

/// What a `halfway render` command (its words after `render`) writes, relative to `dir`: each
/// job's files (picture, AOVs, sidecar) and the log, worked out from the options as README's
/// "Pipelines" states them. With `--shard I/N`, the jobs sorted by picture path and cut into N
/// contiguous parts; `whole` ignores the shard.
struct Plan {
    jobs: Vec<Vec<PathBuf>>,
    log: Option<PathBuf>,
}

impl Plan {
    fn files(&self) -> BTreeSet<PathBuf> {
        self.jobs.iter().flatten().chain(&self.log).cloned().collect()
    }
}

fn render_plan(args: &[String], dir: &Path, whole: bool) -> Plan {
    const FLAGS: [&str; 8] =
        ["--sidecar", "--objects", "--force", "--replace-lights", "--linear", "--allow-outside", "--quiet", "-q"];
    let (mut scenes, mut options) = (Vec::new(), std::collections::HashMap::new());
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
    // Scenes: lists read, globs (folder/*.ext) expanded as sh does, sorted.
    let mut stems = Vec::new();
    for s in scenes {
        let paths: Vec<PathBuf> = if let Some(list) = s.strip_prefix('@') {
            let text = std::fs::read_to_string(dir.join(list)).unwrap();
            text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')).map(PathBuf::from).collect()
        } else if let Some((folder, ext)) = s.split_once("/*") {
            let mut found: Vec<PathBuf> = std::fs::read_dir(dir.join(folder))
                .unwrap()
                .map(|e| e.unwrap().path())
                .filter(|p| p.to_string_lossy().ends_with(ext))
                .collect();
            found.sort();
            found
        } else {
            vec![PathBuf::from(s)]
        };
        stems.extend(paths.iter().map(|p| p.file_stem().unwrap().to_string_lossy().into_owned()));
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
    let pattern = &options["-o"];
    let aovs: Vec<String> = match options.get("--aov").map(String::as_str) {
        None => Vec::new(),
        Some("all") => halfway::Aov::ALL.map(|a| a.name().to_string()).to_vec(),
        Some(list) => list.split(',').map(String::from).collect(),
    };
    let mut jobs: Vec<Vec<PathBuf>> = Vec::new();
    for stem in &stems {
        for (v, camera) in views.iter().enumerate() {
            let mut color =
                pattern.replace("{scene}", stem).replace("{camera}", camera).replace("{view}", &v.to_string());
            for width in 1..=12 {
                color = color.replace(&format!("{{view:0{width}}}"), &format!("{v:0width$}"));
            }
            let color = PathBuf::from(color);
            let beside = |suffix: &str| {
                color.with_file_name(format!("{}.{suffix}", color.file_stem().unwrap().to_string_lossy()))
            };
            let mut files = vec![color.clone()];
            files.extend(aovs.iter().map(|a| beside(&format!("{a}.exr"))));
            if options.contains_key("--sidecar") {
                files.push(beside("json"));
            }
            jobs.push(files);
        }
    }
    jobs.sort_by(|a, b| a[0].cmp(&b[0]));
    if let (Some(shard), false) = (options.get("--shard"), whole) {
        let (i, n) = shard.split_once('/').unwrap();
        let (i, n): (usize, usize) = (i.parse().unwrap(), n.parse().unwrap());
        let len = jobs.len();
        jobs = jobs[i * len / n..(i + 1) * len / n].to_vec();
    }
    Plan { jobs, log: options.get("--log").map(PathBuf::from) }
}

/// The files `words` (a `halfway` command) writes, relative to its folder.
fn outputs(words: &[String], dir: &Path) -> BTreeSet<PathBuf> {
    match words.get(1).map(String::as_str) {
        Some("render") => render_plan(&words[2..], dir, false).files(),
        _ => BTreeSet::new(),
    }
}

/// Checks that each of `files` in `dir` is what its extension says, whole.
fn assert_valid(dir: &Path, files: &BTreeSet<PathBuf>, what: &str) {
    for file in files {
        let bytes = std::fs::read(dir.join(file)).unwrap();
        match file.extension().and_then(|e| e.to_str()) {
            Some("png") => {
                image::load_from_memory(&bytes).unwrap_or_else(|e| panic!("{what}: {}: {e}", file.display()));
            }
            Some("exr") => {
                assert_eq!(bytes.get(..4), Some(&[0x76, 0x2f, 0x31, 0x01][..]), "{what}: {}", file.display())
            }
            Some("json") => {
                serde_json::from_slice::<serde_json::Value>(&bytes)
                    .unwrap_or_else(|e| panic!("{what}: {}: {e}", file.display()));
            }
            Some("jsonl") => {
                let text = String::from_utf8(bytes).unwrap();
                for line in text.lines() {
                    let v: serde_json::Value = serde_json::from_str(line).unwrap();
                    assert_eq!(v["status"], "rendered", "{what}: {}: {line}", file.display());
                }
                assert!(!text.is_empty(), "{what}: {} is empty", file.display());
            }
            _ => panic!("{what}: wrote {}, which no option names", file.display()),
        }
    }
}

/// Runs `command` (bound) with `sh` in `folder` and checks that it wrote exactly what `says` (a
/// `halfway` command; `command` itself by default) names; the files written.
fn run_and_check(command: &str, folder: &Path, env: &[(&str, &str)], says: Option<&str>) -> BTreeSet<PathBuf> {
    let says = says.unwrap_or(command);
    let before = files_under(folder);
    let run = run_sh(command, folder, env);
    assert!(run.status.success(), "`{command}` exited with {}:\n{}", run.status, String::from_utf8_lossy(&run.stderr));
    let written: BTreeSet<PathBuf> = files_under(folder).difference(&before).cloned().collect();
    let expected = outputs(&words(says, env), folder);
    assert_eq!(written, expected, "`{command}` wrote other files than it says");
    assert_valid(folder, &written, command);
    if words(says, env).get(1).is_some_and(|w| w == "probe") {
        let text = String::from_utf8_lossy(&run.stdout);
        assert!(text.starts_with("pixel ") && text.contains("rendered ("), "`{command}` printed:\n{text}");
    }
    written
}

#[test]
fn every_halfway_command_of_the_readme_runs_as_typed() {
    let readme = std::fs::read_to_string(root().join("README.md")).unwrap();
    let commands = halfway_commands(&readme);
    // Today's README: 5 examples of the command line, 3 of pipelines, 1 probe, 1 dataset.
    assert!(commands.len() >= 10, "found only {} halfway commands in README.md: {commands:#?}", commands.len());
    for (i, command) in commands.iter().enumerate() {
        let Some(bound) = bind(command) else {
            eprintln!("note: skipped (a Khronos sample it names is absent): {command}");
            continue;
        };
        let folder = fixture(&format!("readme-{i}"));
        run_and_check(&bound, &folder, &[], None);
        std::fs::remove_dir_all(&folder).unwrap();
    }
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
    let expected: BTreeSet<PathBuf> = whole.jobs[..2 * len / 16].iter().flatten().cloned().collect();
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
fn the_readme_commands_are_found_and_bound() {
    let commands = halfway_commands(
        "```sh\n# a comment\nhalfway render model.glb -o out.png \\\n    --light point:at=0,1,2\ncargo test\n```\n```text\nhalfway render SCENE...\n```\n",
    );
    assert_eq!(commands, ["halfway render model.glb -o out.png --light point:at=0,1,2"]);
    assert_eq!(bind(&commands[0]).unwrap(), "halfway render assets/spheres.gltf -o out.png --light point:at=0,1,2");
    let w = words("halfway render @s.txt -o 'out/{scene}_{view:03}.png' --shard \"${I}/16\" # four", &[("I", "3")]);
    assert_eq!(w, ["halfway", "render", "@s.txt", "-o", "out/{scene}_{view:03}.png", "--shard", "3/16"]);
}
