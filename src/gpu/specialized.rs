//! Each pipeline's own shader modules: the shader's code with its specialization's values in
//! place of the override constants, and the code those values rule out taken away.
//!
//! The generic shader holds every path (clearcoat, every texture slot, the AOVs, the shadow
//! lookups) behind `if`s on its override constants. A driver handed the whole of it with the
//! constants beside it (wgpu's `PipelineCompilationOptions::constants`) inlines and translates
//! all of it before its own optimizer finds that most of it never runs. On lavapipe that was
//! most of a pipeline's build: a textured material's pipeline took 72 ms with the dead clearcoat
//! and shadow-output branches in, 27 ms without them (`halfway render` of
//! TextureTransformMultiTest, 11 pipelines, 2 cores).
//!
//! So a [`Code`] parses its WGSL once, and for each stage of a pipeline makes a module of that
//! entry point alone: naga puts the values in (`process_overrides`, which also folds every
//! expression they decide), then [`prune`] replaces each `if` whose condition is now known by
//! the branch taken, drops what follows a `return`, `discard`, `break` or `continue` and the
//! loops that end before their first turn (the lights of a kind the pipeline has none of), and
//! naga's compaction drops the functions and bindings nothing calls any more. Only code that cannot run
//! goes: every operation that runs is the one the driver would have kept, in the same order, so
//! the pixels are those of the whole shader with its constants (`tests/verify.rs` holds the
//! tiers to each other and to the reference; the golden suite holds every byte).
//!
//! A condition is known where it is a literal, a constant, or a comparison, bit operation or
//! logical operation of known values, including the result of a call of a function whose body
//! is one `return` of such an expression of its arguments (the shader's `has_texture(bit)`).
//! Where the text does not parse or validate, the module is made from the text as before, so
//! that its errors reach the caller as wgpu reports them (`shader::located` names the room).

use std::borrow::Cow;
use std::collections::{HashMap, HashSet};
use std::sync::Mutex;

use wgpu::naga;

use naga::valid::{Capabilities, ModuleInfo, ValidationFlags, Validator};
use naga::{Arena, BinaryOperator, Block, Expression, Function, Handle, Literal, Module, ShaderStage, Statement};

/// The most specialized modules a [`Code`] keeps; past it they are made again (a process that
/// meets ever new structures holds what it uses now).
const MOST_MODULES: usize = 64;

/// One stage's module: its entry point and the bits of its constants' values.
type ModuleKey = (ShaderStage, &'static str, Vec<(&'static str, u64)>);

/// A shader's code, parsed once, from which each pipeline's stages are made.
pub struct Code {
    label: String,
    /// The parsed and validated module; `None` where the text did not parse or validate.
    parsed: Option<(Module, ModuleInfo)>,
    /// The module of the text as it is, for the constants to be applied by the driver: made at
    /// once where the text did not parse (so that its error reaches the caller's error scopes),
    /// else only if a specialization fails.
    text: Mutex<Option<wgpu::ShaderModule>>,
    source: String,
    made: Mutex<HashMap<ModuleKey, wgpu::ShaderModule>>,
}

/// A stage's module and whether its constants are already in it.
pub struct Stage {
    /// The module.
    pub module: wgpu::ShaderModule,
    /// The constants are in the code: the pipeline passes none.
    pub resolved: bool,
}

impl Code {
    /// The code of `source`, labelled `label`.
    pub fn new(device: &wgpu::Device, label: &str, source: String) -> Self {
        let parsed = parse(&source);
        let code =
            Code { label: label.to_string(), parsed, text: Mutex::new(None), source, made: Mutex::new(HashMap::new()) };
        if code.parsed.is_none() {
            code.text_module(device);
        }
        code
    }

    /// The module of the text, made on first use.
    fn text_module(&self, device: &wgpu::Device) -> wgpu::ShaderModule {
        let mut text = self.text.lock().unwrap_or_else(|e| e.into_inner());
        text.get_or_insert_with(|| {
            device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(&self.label),
                source: wgpu::ShaderSource::Wgsl(self.source.as_str().into()),
            })
        })
        .clone()
    }

    /// The module of `entry` (a `stage` entry point) with `constants` in it; the text's module,
    /// with the constants left to the driver, where that cannot be made.
    pub fn stage(
        &self,
        device: &wgpu::Device,
        stage: ShaderStage,
        entry: &'static str,
        constants: &[(&'static str, f64)],
    ) -> Stage {
        let key: ModuleKey = (stage, entry, constants.iter().map(|&(name, value)| (name, value.to_bits())).collect());
        if let Some(module) = self.made.lock().unwrap_or_else(|e| e.into_inner()).get(&key) {
            return Stage { module: module.clone(), resolved: true };
        }
        let Some(specialized) = self.parsed.as_ref().and_then(|parsed| specialize(parsed, stage, entry, constants))
        else {
            return Stage { module: self.text_module(device), resolved: false };
        };
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some(&self.label),
            source: wgpu::ShaderSource::Naga(Cow::Owned(specialized)),
        });
        let mut made = self.made.lock().unwrap_or_else(|e| e.into_inner());
        if made.len() >= MOST_MODULES {
            made.clear();
        }
        made.insert(key, module.clone());
        Stage { module, resolved: true }
    }
}

/// `source` parsed and validated; `None` where it is not valid WGSL.
fn parse(source: &str) -> Option<(Module, ModuleInfo)> {
    let module = naga::front::wgsl::parse_str(source).ok()?;
    let info = Validator::new(ValidationFlags::all(), Capabilities::all()).validate(&module).ok()?;
    Some((module, info))
}

/// The naga module of `entry` alone, its overrides replaced by `constants` and the code they
/// rule out removed; `None` where naga refuses the values or the result does not validate.
fn specialize(
    (module, info): &(Module, ModuleInfo),
    stage: ShaderStage,
    entry: &str,
    constants: &[(&str, f64)],
) -> Option<Module> {
    let mut one = module.clone();
    one.entry_points.retain(|ep| ep.stage == stage && ep.name == entry);
    if one.entry_points.is_empty() {
        return None;
    }
    let mut values = naga::back::PipelineConstants::default();
    for &(name, value) in constants {
        values.insert(name.to_string(), value);
    }
    // `info` is the whole module's; naga reads it only where nothing is to be replaced.
    let (resolved, _) = naga::back::pipeline_constants::process_overrides(&one, info, None, &values).ok()?;
    let mut resolved = resolved.into_owned();
    prune(&mut resolved);
    naga::compact::compact(&mut resolved, naga::compact::KeepUnused::No);
    // A module that would not validate is not handed on (the text's takes its place): about
    // 0.2 ms against the 2 ms of the above.
    Validator::new(ValidationFlags::all(), Capabilities::all()).validate(&resolved).ok()?;
    Some(resolved)
}

/// A value known before the shader runs.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Value {
    Bool(bool),
    U32(u32),
    I32(i32),
}

/// What a function's code can know: its expressions, its arguments' values where known, and the
/// known results of the calls it made.
struct Known<'a> {
    module: &'a Module,
    expressions: &'a Arena<Expression>,
    arguments: &'a [Option<Value>],
    calls: HashMap<Handle<Expression>, Value>,
}

impl Known<'_> {
    /// The value of `expression`, where it is known.
    fn value(&self, expression: Handle<Expression>) -> Option<Value> {
        match self.expressions[expression] {
            Expression::Literal(literal) => literal_value(literal),
            Expression::Constant(constant) => {
                match self.module.global_expressions[self.module.constants[constant].init] {
                    Expression::Literal(literal) => literal_value(literal),
                    _ => None,
                }
            }
            Expression::FunctionArgument(i) => self.arguments.get(i as usize).copied().flatten(),
            Expression::CallResult(_) => self.calls.get(&expression).copied(),
            Expression::Unary { op: naga::UnaryOperator::LogicalNot, expr } => match self.value(expr)? {
                Value::Bool(b) => Some(Value::Bool(!b)),
                _ => None,
            },
            Expression::Binary { op, left, right } => binary(op, self.value(left)?, self.value(right)?),
            _ => None,
        }
    }
}

fn literal_value(literal: Literal) -> Option<Value> {
    match literal {
        Literal::Bool(b) => Some(Value::Bool(b)),
        Literal::U32(u) => Some(Value::U32(u)),
        Literal::I32(i) => Some(Value::I32(i)),
        _ => None,
    }
}

/// `a op b`, for the operations of bools and 32-bit integers a condition is made of.
fn binary(op: BinaryOperator, a: Value, b: Value) -> Option<Value> {
    use BinaryOperator as B;
    use Value::{Bool, I32, U32};
    let ordered = |o: std::cmp::Ordering| match op {
        B::Less => Some(o.is_lt()),
        B::LessEqual => Some(o.is_le()),
        B::Greater => Some(o.is_gt()),
        B::GreaterEqual => Some(o.is_ge()),
        _ => None,
    };
    Some(match (op, a, b) {
        (B::Equal, a, b) => Bool(a == b),
        (B::NotEqual, a, b) => Bool(a != b),
        (B::LogicalAnd | B::And, Bool(x), Bool(y)) => Bool(x && y),
        (B::LogicalOr | B::InclusiveOr, Bool(x), Bool(y)) => Bool(x || y),
        (B::And, U32(x), U32(y)) => U32(x & y),
        (B::InclusiveOr, U32(x), U32(y)) => U32(x | y),
        (B::Add, U32(x), U32(y)) => U32(x.wrapping_add(y)),
        (_, U32(x), U32(y)) => Bool(ordered(x.cmp(&y))?),
        (_, I32(x), I32(y)) => Bool(ordered(x.cmp(&y))?),
        _ => return None,
    })
}

/// Prunes every function of `module`: each `if` whose condition is known replaced by the branch
/// it takes, what follows a statement that leaves its block dropped, and each loop that ends
/// before its first turn ([`never_enters`]) dropped.
fn prune(module: &mut Module) {
    // Functions whose result is known from their arguments: a body of one `return`.
    let returns: HashMap<Handle<Function>, Handle<Expression>> = module
        .functions
        .iter()
        .filter_map(|(handle, function)| {
            let mut body = function.body.iter().filter(|s| !matches!(s, Statement::Emit(_)));
            match (body.next(), body.next()) {
                (Some(&Statement::Return { value: Some(value) }), None) => Some((handle, value)),
                _ => None,
            }
        })
        .collect();
    // Each body is taken out to be pruned against the module it belongs to, then put back.
    let pruned = |module: &Module, function: &Function, body: Block| {
        let mut known = Known { module, expressions: &function.expressions, arguments: &[], calls: HashMap::new() };
        prune_block(&mut known, &returns, body, true).0
    };
    let handles: Vec<Handle<Function>> = module.functions.iter().map(|(h, _)| h).collect();
    for handle in handles {
        let body = std::mem::take(&mut module.functions[handle].body);
        let body = pruned(module, &module.functions[handle], body);
        settle(&mut module.functions[handle], body);
    }
    for i in 0..module.entry_points.len() {
        let body = std::mem::take(&mut module.entry_points[i].function.body);
        let body = pruned(module, &module.entry_points[i].function, body);
        settle(&mut module.entry_points[i].function, body);
    }
}

/// Whether a loop of `body`, following the statements `before`, leaves before its first
/// iteration: a `for (var j = a; j < b; j++)` whose `a` and `b` are known and whose test fails
/// at `a` (the shader's loop over the lights of a kind the scene has none of). It is known only
/// where `j` was set to `a` by the statement just before the loop, and the body's first
/// statement is the test, with a `break` for one branch and nothing in the other; such a loop
/// runs neither its body nor its `continuing` block.
fn never_enters(known: &Known, before: &Block, body: &Block) -> bool {
    let last = before.iter().rev().find(|s| !matches!(s, Statement::Emit(_)));
    let Some(&Statement::Store { pointer, value }) = last else { return false };
    let local = |pointer: Handle<Expression>| match known.expressions[pointer] {
        Expression::LocalVariable(v) => Some(v),
        _ => None,
    };
    let (Some(counter), Some(start)) = (local(pointer), known.value(value)) else { return false };
    let Some(test) = body.iter().position(|s| !matches!(s, Statement::Emit(_))) else { return false };
    let Statement::If { condition, ref accept, ref reject } = body[test] else { return false };
    // The test and its load are evaluated in the loop, after the store (an expression evaluated
    // before the store would hold the variable's older value).
    let evaluated_here = |e: Handle<Expression>| {
        body[..test].iter().any(|s| matches!(s, Statement::Emit(range) if range.clone().any(|h| h == e)))
    };
    let is_break = |b: &Block| b.len() == 1 && matches!(b[0], Statement::Break);
    let breaks_when = match (accept.is_empty(), reject.is_empty()) {
        (true, false) if is_break(reject) => false,
        (false, true) if is_break(accept) => true,
        _ => return false,
    };
    let Expression::Binary { op, left, right } = known.expressions[condition] else { return false };
    let Expression::Load { pointer: loaded } = known.expressions[left] else { return false };
    if local(loaded) != Some(counter) || !evaluated_here(condition) || !evaluated_here(left) {
        return false;
    }
    let Some(bound) = known.value(right) else { return false };
    binary(op, start, bound) == Some(Value::Bool(breaks_when))
}

/// Gives `function` its pruned `body`, and forgets the names of the expressions that only the
/// removed code evaluated: naga's compaction keeps every named expression, and one that is the
/// result of a call no longer made would name a function no longer there.
fn settle(function: &mut Function, body: Block) {
    fn evaluated(block: &Block, live: &mut HashSet<Handle<Expression>>) {
        for statement in block.iter() {
            match statement {
                Statement::Emit(range) => live.extend(range.clone()),
                Statement::Call { result: Some(result), .. } => {
                    live.insert(*result);
                }
                Statement::Block(inner) => evaluated(inner, live),
                Statement::If { accept, reject, .. } => {
                    evaluated(accept, live);
                    evaluated(reject, live);
                }
                Statement::Loop { body, continuing, .. } => {
                    evaluated(body, live);
                    evaluated(continuing, live);
                }
                Statement::Switch { cases, .. } => cases.iter().for_each(|case| evaluated(&case.body, live)),
                _ => {}
            }
        }
    }
    let mut live = HashSet::new();
    evaluated(&body, &mut live);
    function.named_expressions.retain(|handle, _| live.contains(handle));
    function.body = body;
}

/// `block` pruned, and whether it ends by leaving (a `return`, `discard`, `break` or
/// `continue`), so that what follows it cannot run. With `cut`, what follows such a statement
/// goes; without it (the body of a loop with a `continuing` block or a `break if`, which may read
/// what the body evaluates, and would then name a call no longer made) it stays.
fn prune_block(
    known: &mut Known,
    returns: &HashMap<Handle<Function>, Handle<Expression>>,
    block: Block,
    cut: bool,
) -> (Block, bool) {
    let mut out = Block::with_capacity(block.len());
    let mut left = false;
    for (statement, span) in block.span_into_iter() {
        if left && cut {
            break;
        }
        match statement {
            Statement::Call { function, ref arguments, result: Some(result) } => {
                if let Some(&value) = returns.get(&function) {
                    let arguments: Vec<Option<Value>> = arguments.iter().map(|&a| known.value(a)).collect();
                    let callee = Known {
                        module: known.module,
                        expressions: &known.module.functions[function].expressions,
                        arguments: &arguments,
                        calls: HashMap::new(),
                    };
                    if let Some(v) = callee.value(value) {
                        known.calls.insert(result, v);
                    }
                }
                out.push(statement, span);
            }
            Statement::If { condition, accept, reject } => match known.value(condition) {
                Some(Value::Bool(taken)) => {
                    let (taken, leaves) = prune_block(known, returns, if taken { accept } else { reject }, true);
                    if !taken.is_empty() {
                        out.push(Statement::Block(taken), span);
                    }
                    left |= leaves;
                }
                _ => {
                    let (accept, _) = prune_block(known, returns, accept, true);
                    let (reject, _) = prune_block(known, returns, reject, true);
                    out.push(Statement::If { condition, accept, reject }, span);
                }
            },
            Statement::Block(inner) => {
                let (inner, leaves) = prune_block(known, returns, inner, true);
                out.push(Statement::Block(inner), span);
                left |= leaves;
            }
            Statement::Loop { body, continuing, break_if } => {
                if never_enters(known, &out, &body) {
                    continue;
                }
                let cut = continuing.is_empty() && break_if.is_none();
                let (body, _) = prune_block(known, returns, body, cut);
                let (continuing, _) = prune_block(known, returns, continuing, true);
                out.push(Statement::Loop { body, continuing, break_if }, span);
            }
            Statement::Switch { selector, cases } => {
                let cases = cases
                    .into_iter()
                    .map(|mut case| {
                        case.body = prune_block(known, returns, std::mem::take(&mut case.body), true).0;
                        case
                    })
                    .collect();
                out.push(Statement::Switch { selector, cases }, span);
            }
            Statement::Return { .. } | Statement::Kill | Statement::Break | Statement::Continue => {
                out.push(statement, span);
                left = true;
            }
            other => out.push(other, span),
        }
    }
    (out, left)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gpu::shader::SHADER_SOURCE;

    /// The names of the functions a module still has.
    fn functions(module: &Module) -> Vec<String> {
        let mut names: Vec<String> = module.functions.iter().filter_map(|(_, f)| f.name.clone()).collect();
        names.sort();
        names
    }

    fn valid(module: &Module) -> bool {
        Validator::new(ValidationFlags::all(), Capabilities::all()).validate(module).is_ok()
    }

    const SMALL: &str = r#"
override FLAGS: u32;
override DONE: bool;
override FIRST: u32;
override END: u32;
fn has(bit: u32) -> bool { return (FLAGS & bit) != 0u; }
fn in_loop(x: f32, j: u32) -> f32 { return x + f32(j); }
fn in_while(x: f32) -> f32 { return x - 1.0; }
fn with_one(x: f32) -> f32 { return x + 1.0; }
fn with_two(x: f32) -> f32 { return x * 2.0; }
fn not_done(x: f32) -> f32 { return x * 3.0; }
fn unknown(x: f32) -> f32 { return x * 4.0; }
@fragment fn fs(@location(0) x: f32) -> @location(0) vec4<f32> {
    var c = x;
    if has(1u) { c = with_one(c); }
    if has(2u) { let twice = with_two(c); c = twice; }
    if x > 0.5 { c = unknown(c); }
    let first = FIRST;
    for (var j = first; j < END; j++) { c = in_loop(c, j); }
    // The test is evaluated before the store: it reads FIRST, not END.
    var k = first;
    let go = k < END;
    k = END;
    while go { c = in_while(c); break; }
    if DONE { return vec4<f32>(c); }
    return vec4<f32>(not_done(c));
}
"#;

    #[test]
    fn known_branches_go_with_what_only_they_call_and_what_follows_a_return() {
        let parsed = parse(SMALL).expect("the test shader is valid");
        let made = |flags: f64, done: f64, (first, end): (f64, f64)| {
            let values = [("FLAGS", flags), ("DONE", done), ("FIRST", first), ("END", end)];
            let module = specialize(&parsed, ShaderStage::Fragment, "fs", &values).expect("specializes");
            assert!(valid(&module), "{values:?}: the module validates");
            functions(&module)
        };
        // `unknown`'s condition depends on the fragment: kept under every value. The loop runs
        // where FIRST < END.
        let never = (2.0, 2.0);
        // The `while`, whose test was evaluated before its variable's last store, is never known.
        assert_eq!(made(1.0, 1.0, never), ["has", "in_while", "unknown", "with_one"]);
        assert_eq!(made(2.0, 0.0, never), ["has", "in_while", "not_done", "unknown", "with_two"]);
        assert_eq!(made(3.0, 0.0, (3.0, 1.0)), ["has", "in_while", "not_done", "unknown", "with_one", "with_two"]);
        assert_eq!(made(0.0, 1.0, (1.0, 2.0)), ["has", "in_loop", "in_while", "unknown"]);
        assert_eq!(made(0.0, 1.0, (0.0, 2.0)), ["has", "in_loop", "in_while", "unknown"]);
        // Without values for its overrides nothing is made (the driver's constants then apply).
        let all = [("FLAGS", 1.0), ("DONE", 1.0), ("FIRST", 0.0), ("END", 0.0)];
        assert!(specialize(&parsed, ShaderStage::Fragment, "fs", &all[..2]).is_none());
        assert!(specialize(&parsed, ShaderStage::Vertex, "fs", &all).is_none());
    }

    #[test]
    fn a_loop_whose_continuing_block_reads_its_body_keeps_the_body_whole() {
        // Its `continuing` reads `x`, a call's result: cutting the body after the known `break`
        // would leave `x` naming a call no longer made (and naga's compaction panicking).
        let shader = r#"
override DONE: bool;
fn g(x: f32) -> f32 { return x * 5.0; }
@fragment fn fs(@location(0) x0: f32) -> @location(0) vec4<f32> {
    var c = x0;
    loop {
        if DONE { break; }
        let x = g(c);
        continuing { c = c + x; break if c > 10.0; }
    }
    return vec4<f32>(c);
}
"#;
        let parsed = parse(shader).expect("the test shader is valid");
        for done in [0.0, 1.0] {
            let module = specialize(&parsed, ShaderStage::Fragment, "fs", &[("DONE", done)]).expect("specializes");
            assert!(valid(&module));
            assert_eq!(functions(&module), ["g"]);
        }
    }

    /// The first sphere of assets/spheres.gltf's constants, with `changes` made by name.
    fn constants(changes: &[(&str, f64)]) -> Vec<(&'static str, f64)> {
        use crate::gpu::specialize::{LightKey, MaterialKey, Specialization, ViewKey};
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/assets/spheres.gltf");
        let scene = crate::scene::gltf::load_gltf(path, &Default::default()).unwrap().scene;
        let specialization = Specialization {
            lights: LightKey::of(&scene.lights),
            material: MaterialKey::of(&scene.materials[0], &scene.meshes[0]),
            view: ViewKey::of(&crate::render::View::new(scene.cameras[0].clone(), 8, 8), None, false),
        };
        let mut all = specialization.constants().to_vec();
        for &(name, value) in changes {
            all.iter_mut().find(|(n, _)| *n == name).unwrap_or_else(|| panic!("{name} is a constant")).1 = value;
        }
        all
    }

    #[test]
    fn every_entry_point_of_the_shader_specializes_to_a_valid_smaller_module() {
        let parsed = parse(SHADER_SOURCE).expect("the shader is valid");
        let everything_on = [
            ("DIRECTIONAL_LIGHTS", 2.0),
            ("POINT_LIGHTS", 2.0),
            ("SPOT_LIGHTS", 2.0),
            ("RANGED_LIGHTS", 1.0),
            ("GENERAL_ATTENUATION", 1.0),
            ("TEXTURES", f64::from(u32::MAX >> 22)),
            ("VERTEX_COLOR", 1.0),
            ("CLEARCOAT", 1.0),
            ("SPOT_MAPS", 0.0),
            ("SHADOW_FILTER", 3.0),
        ];
        let everything = constants(&everything_on);
        let plain = constants(&[
            ("DIRECTIONAL_LIGHTS", 1.0),
            ("POINT_LIGHTS", 0.0),
            ("SPOT_LIGHTS", 0.0),
            ("TEXTURES", 0.0),
            ("CLEARCOAT", 0.0),
            ("SHADOW_FILTER", 0.0),
        ]);
        // Everything on but the spots' maps known: one face each, a cube each (the last value
        // of a name is the one `constants` keeps).
        let one_face = constants(&[&everything_on[..], &[("SPOT_MAPS", 1.0)]].concat());
        let cubes = constants(&[&everything_on[..], &[("SPOT_MAPS", 6.0)]].concat());
        for ep in &parsed.0.entry_points {
            let (stage, entry) = (ep.stage, ep.name.as_str());
            let sets = [
                ("everything", &everything),
                ("plain", &plain),
                ("spots of one face", &one_face),
                ("spot cubes", &cubes),
            ];
            for (what, values) in sets {
                let module =
                    specialize(&parsed, stage, entry, values).unwrap_or_else(|| panic!("{entry} ({what}) specializes"));
                assert!(valid(&module), "{entry} ({what}): the specialized module validates");
            }
            // The whole code with the same values, unpruned, against the pruned.
            let whole = |values: &[(&str, f64)]| {
                let mut one = parsed.0.clone();
                one.entry_points.retain(|e| e.stage == stage && e.name == entry);
                let mut constants = naga::back::PipelineConstants::default();
                constants.extend(values.iter().map(|&(n, v)| (n.to_string(), v)));
                naga::back::pipeline_constants::process_overrides(&one, &parsed.1, None, &constants)
                    .unwrap()
                    .0
                    .into_owned()
            };
            let pruned = specialize(&parsed, stage, entry, &plain).unwrap();
            assert!(pruned.functions.len() <= whole(&plain).functions.len(), "{entry}");
            if entry == "fs_main" {
                let (before, after) = (functions(&whole(&plain)), functions(&pruned));
                for gone in ["clearcoated_color", "clearcoat_sum", "pcf", "shadow_share", "point_sample", "spot_sample"]
                {
                    assert!(before.iter().any(|f| f == gone), "{gone} is in the whole code");
                    assert!(!after.iter().any(|f| f == gone), "{gone} is gone from a plain fs_main");
                }
                let all = functions(&specialize(&parsed, stage, entry, &everything).unwrap());
                for kept in ["pcf", "point_sample", "spot_sample", "directional_sample", "clearcoat_sum"] {
                    assert!(all.iter().any(|f| f == kept), "{kept} is in fs_main with everything on");
                }
            }
        }
    }
}
