//! Parameter sweeps (`xynr sweep`, `xynr merge`, Python's `xynr.sweep`): a grid of scenario
//! variants, one row of results per point, and the one table format the three share.
//!
//! A point is the base scenario with each varied field set to one of its values (the fields'
//! grid, the first `--vary` slowest). Its row depends on the point alone: the run is
//! deterministic and the robust score uses the sweep's seed, so shards, thread counts and
//! executors never change a number, and the shards' tables merge into the unsharded one byte
//! for byte. Each table names its sweep by a fingerprint of the scenario text, the vary list
//! and the options, which `merge` compares.

use crate::app::fields;
use crate::app::float_text::push_f64;
use crate::app::resolve::{resolve, Resolved};
use crate::app::robust as rb;
use crate::app::scenario::Scenario;
use crate::error::{FileError, InputError, SweepArg, XynrError};
use crate::maps::Impl;
use crate::sim::simulate::perturb::{splitmix64, unit};
use toml::{Table, Value};

/// The library's result: the grid and the points return [`crate::Result`], whose sweep errors
/// ([`InputError::Sweep`]) name the argument, for `xynr sweep` to spell as its flag.
type Result<T> = crate::Result<T>;

/// A sweep table that cannot be read or joined ([`InputError::SweepTable`]); the message names
/// the table (or `merge`) and says what to give instead.
fn table_error(message: String) -> XynrError {
    InputError::SweepTable(message).into()
}

/// A sweep error about `arg`.
fn refused(arg: SweepArg, message: impl Into<String>) -> XynrError {
    InputError::Sweep {
        arg,
        message: message.into(),
    }
    .into()
}

/// A sweep error about the varied field `key` with its SPEC `spec`.
fn varied(key: &str, spec: &str, message: impl std::fmt::Display) -> XynrError {
    refused(SweepArg::Varied(format!("{key}={spec}")), message.to_string())
}

/// The varied scenario's table written back as TOML (it was read from TOML, so this fails only
/// on a value TOML cannot hold).
fn toml_text(file: &str, t: &Table) -> Result<String> {
    toml::to_string(t).map_err(|e| {
        FileError::Scenario {
            file: file.to_string(),
            message: format!("cannot write the varied scenario: {e}"),
        }
        .into()
    })
}

/// Most points a sweep runs unless `--max-points` raises it: beyond this a SPEC is more
/// likely a typo (`0:10:1000` for `0:10:10`) than a study.
pub const MAX_POINTS: usize = 10_000;

/// One `--vary FIELD=SPEC`: the field's path and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Vary {
    /// The dotted path ([`fields::resolve`]).
    pub field: String,
    /// The SPEC as given (part of the fingerprint).
    pub spec: String,
    pub values: Vec<Value>,
}

/// What a point runs besides the closed loop.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Options {
    /// Score each point with the robustness sweep (`xynr robust`), `quick` its short form.
    pub robust: bool,
    pub quick: bool,
    /// The robustness sweep's seed (the same for every point: a row equals `xynr robust
    /// --seed SEED` on the point's scenario).
    pub seed: u64,
}

/// A sweep: the base scenario's text and the varied fields.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// What error messages call the scenario.
    pub file: String,
    /// The base scenario's name (the table is `NAME-sweep.csv`).
    pub name: String,
    /// The base scenario's TOML text and its table.
    pub source: String,
    table: Table,
    pub vary: Vec<Vary>,
    pub options: Options,
}

/// The values of a SPEC: `a:b:k` (k evenly spaced values from a to b), a TOML array
/// `[v1, v2, …]`, or `random(a, b, k, seed)` (k uniform draws in [a, b]). The message of an
/// error says what is wrong; the caller names the flag.
pub fn spec_values(spec: &str) -> std::result::Result<Vec<Value>, String> {
    let s = spec.trim();
    let number = |t: &str, what: &str| -> std::result::Result<f64, String> {
        let x: f64 = t
            .trim()
            .parse()
            .map_err(|_| format!("{what} {:?} is not a number", t.trim()))?;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(format!("{what} {x} is not finite"))
        }
    };
    let count = |t: &str| -> std::result::Result<usize, String> {
        t.trim()
            .parse()
            .map_err(|_| format!("the count {:?} is not a whole number", t.trim()))
    };
    let values = if s.starts_with('[') {
        let t: Table = format!("v = {s}")
            .parse()
            .map_err(|e: toml::de::Error| format!("not a TOML array: {}", e.message().trim()))?;
        match t.get("v") {
            Some(Value::Array(a)) => a.clone(),
            _ => return Err("not a TOML array".into()),
        }
    } else if let Some(args) = s.strip_prefix("random(").and_then(|r| r.strip_suffix(')')) {
        let a: Vec<&str> = args.split(',').collect();
        let [lo, hi, k, seed] = a[..] else {
            return Err("random takes four arguments: random(a, b, k, seed)".into());
        };
        let (lo, hi, k) = (
            number(lo, "the lower bound")?,
            number(hi, "the upper bound")?,
            count(k)?,
        );
        let seed: u64 = seed
            .trim()
            .parse()
            .map_err(|_| format!("the seed {:?} is not a whole number", seed.trim()))?;
        if !(lo <= hi) {
            return Err(format!("the lower bound {lo} is above the upper bound {hi}"));
        }
        (0..k as u64)
            .map(|j| Value::Float(lo + (hi - lo) * unit(splitmix64(seed ^ splitmix64(j)))))
            .collect()
    } else if let [a, b, k] = s.split(':').collect::<Vec<_>>()[..] {
        let (a, b, k) = (number(a, "the start")?, number(b, "the end")?, count(k)?);
        if k == 1 && a != b {
            return Err(format!(
                "one value from {a} to {b} is ambiguous: give k >= 2, or a:a:1 for the single value"
            ));
        }
        (0..k)
            .map(|i| {
                let x = if i + 1 == k {
                    b
                } else {
                    a + (b - a) * i as f64 / (k - 1) as f64
                };
                Value::Float(x)
            })
            .collect()
    } else {
        return Err("write a:b:k (k evenly spaced values), [v1, v2, ...] or random(a, b, k, seed)".into());
    };
    if values.is_empty() {
        return Err("it gives no values".into());
    }
    Ok(values)
}

/// A value as its TOML text (the table's cells, the Python columns).
pub fn value_text(v: &Value) -> String {
    match v {
        // shortest round trip, as TOML writes it: `{:?}`'s text, without `core::fmt`
        Value::Float(x) => {
            let mut s = String::new();
            push_f64(&mut s, *x);
            s
        }
        v => v.to_string(),
    }
}

/// 64-bit FNV-1a of `bytes`: the fingerprint's hash, fixed forever (std's hasher is not).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

impl Sweep {
    /// The sweep of the scenario `source` (named `file` in messages) over `vary` (each
    /// `FIELD=SPEC`), refusing an unknown field, an empty SPEC or a grid above `max_points`,
    /// each an [`InputError::Sweep`] naming the argument.
    pub fn new(file: &str, source: &str, vary: &[String], options: Options, max_points: usize) -> Result<Sweep> {
        let base = Scenario::parse(file, source)?;
        let mut parsed = Vec::new();
        let table: Table = source.parse().map_err(|e: toml::de::Error| FileError::Scenario {
            file: file.to_string(),
            message: format!("not a TOML table: {}", e.message().trim()),
        })?;
        for arg in vary {
            let (field, spec) = arg.split_once('=').ok_or_else(|| {
                refused(
                    SweepArg::Varied(arg.clone()),
                    "write FIELD=SPEC, for example plan.duration=6:10:5",
                )
            })?;
            let values =
                spec_values(spec).map_err(|e| refused(SweepArg::Varied(arg.clone()), format!("SPEC {spec:?}: {e}")))?;
            parsed.push((field.trim().to_string(), spec.trim().to_string(), values));
        }
        Sweep::with_values(file, &base, table, parsed, options, max_points)
    }

    /// [`Sweep::new`] with the values given (Python's lists and arrays): `(field, spec, values)`.
    pub fn with_values(
        file: &str,
        base: &Scenario,
        table: Table,
        vary: Vec<(String, String, Vec<Value>)>,
        options: Options,
        max_points: usize,
    ) -> Result<Sweep> {
        if vary.is_empty() {
            return Err(refused(
                SweepArg::Vary,
                "give at least one FIELD=SPEC, for example plan.duration=6:10:5",
            ));
        }
        let mut out: Vec<Vary> = Vec::new();
        for (key, spec, values) in vary {
            let field = fields::resolve(&table, &key).map_err(|e| varied(&key, &spec, e))?;
            if out.iter().any(|v| v.field == field) {
                return Err(varied(
                    &key,
                    &spec,
                    format!("{field} is already varied; give each field once"),
                ));
            }
            if values.is_empty() {
                return Err(varied(&key, &spec, "SPEC gives no values"));
            }
            // as the field's kind (2:4:3 for an integer field is 2, 3, 4), so the table shows
            // the values the points' scenarios hold
            let old = fields::get(&table, &field).map_err(|e| varied(&key, &spec, e))?;
            let values = values.into_iter().map(|v| fields::adapt(v, old)).collect();
            out.push(Vary { field, spec, values });
        }
        let points = out.iter().try_fold(1usize, |p, v| p.checked_mul(v.values.len()));
        match points {
            Some(p) if p <= max_points => {}
            _ => {
                return Err(refused(
                    SweepArg::MaxPoints,
                    format!(
                        "the grid has {} points, more than the {max_points} allowed; raise the limit if that is meant",
                        points.map_or("too many".to_string(), |p| p.to_string())
                    ),
                ))
            }
        }
        if options.robust && !base.has_track {
            return Err(refused(
                SweepArg::Robust,
                format!(
                    "{} has no [track] section, which the robustness score perturbs; add one or leave out the score",
                    base.name
                ),
            ));
        }
        let sweep = Sweep {
            file: file.to_string(),
            name: base.name.clone(),
            source: base.source.clone(),
            table,
            vary: out,
            options,
        };
        // a path that cannot be set, or that names no field of the format, is the flag's error;
        // a value the scenario's validation refuses is the point's row
        for v in &sweep.vary {
            let mut t = sweep.table.clone();
            fields::set(&mut t, &v.field, Some(v.values[0].clone())).map_err(|e| varied(&v.field, &v.spec, e))?;
            let text = toml_text(file, &t)?;
            if let Err(e) = Scenario::parse(file, &text) {
                let msg = e.to_string();
                if msg.contains("unknown field") {
                    let why = format!("{} is not a field of the scenario format ({msg})", v.field);
                    return Err(varied(&v.field, &v.spec, why));
                }
            }
        }
        Ok(sweep)
    }

    /// Number of points of the grid.
    pub fn len(&self) -> usize {
        self.vary.iter().map(|v| v.values.len()).product()
    }

    /// True for a grid without points (never, once built).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The values of point `i` (the first field slowest).
    pub fn point(&self, mut i: usize) -> Vec<&Value> {
        let mut v = Vec::with_capacity(self.vary.len());
        for f in self.vary.iter().rev() {
            let k = f.values.len();
            v.push(&f.values[i % k]);
            i /= k;
        }
        v.reverse();
        v
    }

    /// The points a shard `k` of `n` (1-based) runs: every n-th, from the k-th.
    pub fn shard(&self, k: usize, n: usize) -> Vec<usize> {
        (k - 1..self.len()).step_by(n).collect()
    }

    /// The fingerprint of the sweep: the scenario text, the vary list and the options.
    pub fn fingerprint(&self) -> String {
        let mut s = self.source.clone();
        for v in &self.vary {
            s.push('\0');
            s.push_str(&v.field);
            s.push('=');
            s.push_str(&v.values.iter().map(value_text).collect::<Vec<_>>().join(";"));
        }
        // the robustness settings count only when the points are scored
        let o = &self.options;
        if o.robust {
            s.push_str(&format!("\0robust quick={} seed={}", o.quick, o.seed));
        }
        format!("{:016x}", fnv1a(s.as_bytes()))
    }

    /// The table's first line: the scenario, the point count and the fingerprint.
    pub fn title(&self) -> String {
        let vary: Vec<String> = self.vary.iter().map(|v| format!("{}={}", v.field, v.spec)).collect();
        format!(
            "# xynr sweep of {}: {} points, fingerprint {}; --vary {}{}",
            self.name,
            self.len(),
            self.fingerprint(),
            vary.join(" --vary "),
            if self.options.robust {
                format!(
                    " --robust{} --seed {}",
                    if self.options.quick { " --quick" } else { "" },
                    self.options.seed
                )
            } else {
                String::new()
            }
        )
    }

    /// The table's column names.
    pub fn header(&self) -> String {
        let mut h = vec!["point".to_string()];
        h.extend(self.vary.iter().map(|v| v.field.clone()));
        h.extend(["status"].map(String::from));
        h.extend(OUTPUTS.iter().map(|s| s.to_string()));
        h.push("error".into());
        h.join(",")
    }

    /// The scenario of point `i`, as TOML text.
    pub fn point_text(&self, i: usize) -> Result<String> {
        let mut t = self.table.clone();
        for (f, v) in self.vary.iter().zip(self.point(i)) {
            fields::set(&mut t, &f.field, Some(v.clone()))
                .map_err(|e| refused(SweepArg::Varied(f.field.clone()), e.to_string()))?;
        }
        toml_text(&self.file, &t)
    }

    /// Runs point `i`: never fails, a point that does not plan or run is a row with its error.
    pub fn run_point(&self, i: usize) -> Row {
        let values = self.point(i).into_iter().map(value_text).collect();
        let result = match self.point_text(i) {
            Ok(text) => run_text(&self.file, &text, &self.options),
            Err(e) => Outcome::failed(chain(&e)),
        };
        Row {
            point: i,
            values,
            result,
        }
    }
}

/// What running one point gave (the row without its point and values).
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// "ok", "inaccurate", "stopped" (the run's status) or "failed" (did not plan or run).
    pub status: String,
    /// [`OUTPUTS`]; NaN where there is none (an empty cell).
    pub outputs: [f64; OUTPUTS.len()],
    /// Why the point failed or stopped; empty otherwise.
    pub error: String,
}

impl Outcome {
    fn failed(error: String) -> Outcome {
        Outcome {
            status: "failed".into(),
            outputs: [f64::NAN; OUTPUTS.len()],
            error,
        }
    }
}

/// Runs one point given as its scenario's TOML text (named `file` in messages): checks, plans,
/// runs and with `options.robust` scores it. Never fails: a point that does not plan or run,
/// or even panics, is a failed outcome with its message.
pub fn run_text(file: &str, text: &str, options: &Options) -> Outcome {
    let mut o = Outcome::failed(String::new());
    let run = || run_scenario(file, text, options, &mut o);
    match std::panic::catch_unwind(std::panic::AssertUnwindSafe(run)) {
        Ok(Ok(())) => o,
        Ok(Err(e)) => Outcome::failed(chain(&e)),
        Err(_) => Outcome::failed("internal error (a panic) while running this point; please report it".into()),
    }
}

/// An error's message with its causes, each once ([`crate::chain_message`]).
fn chain(e: &XynrError) -> String {
    crate::chain_message(std::iter::successors(Some(e as &dyn std::error::Error), |e| e.source()))
}

/// The numeric outputs of a row, in the table's order.
pub const OUTPUTS: [&str; 8] = [
    "max_error",
    "final_error",
    "residual",
    "peak_a",
    "min_zeta",
    "t_star",
    "cost",
    "robust_score",
];

/// One point's row.
#[derive(Debug, Clone, PartialEq)]
pub struct Row {
    pub point: usize,
    /// The varied values, as TOML text.
    pub values: Vec<String>,
    pub result: Outcome,
}

/// A CSV cell: quoted when it holds a comma, a quote or a line break.
fn quoted(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\"").replace(['\n', '\r'], " "))
    } else {
        s.to_string()
    }
}

impl Row {
    /// The row's line of the table (no line break).
    pub fn line(&self) -> String {
        let mut cells = vec![self.point.to_string()];
        cells.extend(self.values.iter().map(|v| quoted(v)));
        cells.push(self.result.status.clone());
        cells.extend(
            self.result
                .outputs
                .iter()
                .map(|x| if x.is_finite() { format!("{x:e}") } else { String::new() }),
        );
        cells.push(quoted(&self.result.error));
        cells.join(",")
    }
}

/// Checks, plans, runs (and with `robust`, scores) one scenario into `row`.
fn run_scenario(file: &str, text: &str, options: &Options, row: &mut Outcome) -> Result<()> {
    let sc = Scenario::parse(file, text)?;
    // with --robust, planned once for the run and the trials (prepare also refuses RK4)
    let resolved = if options.robust {
        rb::prepare(&sc)?
    } else {
        resolve(&sc)?
    };
    crate::app::run::check_floor(&resolved)?;
    let o = &mut row.outputs;
    o[5] = t_star(&resolved);
    if let Some(opt) = &resolved.optimization {
        o[6] = opt.stats.cost;
    }
    let s = crate::app::run::run(&resolved, Impl::Auto, &mut std::io::sink())?;
    o[0] = s.max_error;
    o[1] = s.final_error;
    o[2] = s.residual;
    o[3] = s.peak_a;
    o[4] = s.min_lrap.iter().fold(f64::INFINITY, |m, z| m.min(z.abs()));
    row.status = s.status().to_string();
    if let Some((t, why)) = &s.stopped {
        row.error = format!("stopped at t = {t} s: {why}");
    } else if let Some(h) = s.hint() {
        row.error = h;
    }
    if options.robust {
        let spec = rb::Spec::for_table(sc.robust.as_ref(), options.quick);
        let trials = rb::trials(&sc, &spec, options.seed);
        let outcomes = rb::sweep(&resolved, &spec, &trials, 1, &|| {})?;
        row.outputs[7] = rb::overall(&rb::scores(&outcomes));
    }
    Ok(())
}

/// T* of a `duration = "shortest"` plan: the optimised search's when there is one.
fn t_star(r: &Resolved) -> f64 {
    match (&r.optimization, &r.shortest) {
        (Some(o), _) if o.shortest.is_some() => o.shortest.as_ref().map_or(f64::NAN, |s| s.duration),
        (_, Some(s)) => s.duration,
        _ => f64::NAN,
    }
}

/// A table as read back (`xynr merge`, the figure): its comment lines, header and cells.
#[derive(Debug, Clone, PartialEq)]
pub struct Table2 {
    pub comments: Vec<String>,
    pub header: Vec<String>,
    /// Each row's cells (unquoted) and its line as written.
    pub rows: Vec<(Vec<String>, String)>,
}

/// Splits a CSV line into cells, undoing [`quoted`].
fn cells(line: &str) -> Vec<String> {
    let (mut v, mut cur, mut q, mut chars) = (Vec::new(), String::new(), false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, q) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => q = !q,
            (',', false) => v.push(std::mem::take(&mut cur)),
            (c, _) => cur.push(c),
        }
    }
    v.push(cur);
    v
}

impl Table2 {
    /// Parses a table's text; `what` names it in errors.
    pub fn parse(text: &str, what: &str) -> Result<Table2> {
        let mut lines = text.lines();
        let mut comments = Vec::new();
        let header = loop {
            match lines.next() {
                Some(l) if l.starts_with('#') => comments.push(l.to_string()),
                Some(l) => break cells(l),
                None => {
                    return Err(table_error(format!(
                        "{what}: no header line; is it a table of xynr sweep?"
                    )))
                }
            }
        };
        if header.first().map(String::as_str) != Some("point") || comments.is_empty() {
            return Err(table_error(format!("{what}: not a table of xynr sweep (its first line is not \"# xynr sweep of ...\" or its first column is not point)")));
        }
        let rows = lines
            .filter(|l| !l.is_empty())
            .map(|l| {
                let c = cells(l);
                if c.len() != header.len() {
                    return Err(table_error(format!(
                        "{what}: a row has {} cells, the header {}: {l}",
                        c.len(),
                        header.len()
                    )));
                }
                Ok((c, l.to_string()))
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Table2 { comments, header, rows })
    }

    /// The point count and fingerprint of the title line.
    fn title(&self, what: &str) -> Result<(usize, String)> {
        let t = &self.comments[0];
        let parse = || -> Option<(usize, String)> {
            let rest = t.strip_prefix("# xynr sweep of ")?;
            let (_, rest) = rest.split_once(": ")?;
            let (points, rest) = rest.split_once(" points, fingerprint ")?;
            let fp = rest.split(';').next()?;
            Some((points.parse().ok()?, fp.to_string()))
        };
        parse().ok_or_else(|| table_error(format!("{what}: its first line is not a sweep title: {t}")))
    }

    /// The shard line of a sharded table, `(k, n)`; `None` for a whole sweep.
    fn shard(&self) -> Option<(usize, usize)> {
        self.comments.iter().find_map(|c| {
            let (k, n) = c.strip_prefix("# shard ")?.split_once('/')?;
            let n = n.split_whitespace().next()?;
            Some((k.parse().ok()?, n.parse().ok()?))
        })
    }
}

/// The shard line a sharded table carries below its title.
pub fn shard_line(k: usize, n: usize) -> String {
    format!(
        "# shard {k}/{n} (points {}, {}, {}, ...; xynr merge joins the shards)",
        k - 1,
        k - 1 + n,
        k - 1 + 2 * n
    )
}

/// The table text: title, shard line (for a real shard), header and the rows in point order.
pub fn table_text(title: &str, shard: Option<(usize, usize)>, header: &str, lines: &[String]) -> String {
    let mut s = String::from(title);
    s.push('\n');
    if let Some((k, n)) = shard.filter(|&(_, n)| n > 1) {
        s.push_str(&shard_line(k, n));
        s.push('\n');
    }
    s.push_str(header);
    s.push('\n');
    for l in lines {
        s.push_str(l);
        s.push('\n');
    }
    s
}

/// Joins the shards' tables (`(name, text)`) into the whole sweep's, refusing tables of
/// different sweeps (by the fingerprint), a missing or repeated shard or point.
pub fn merge(tables: &[(String, String)]) -> Result<String> {
    let Some((first_name, _)) = tables.first() else {
        return Err(table_error("merge: give the shards' directories".to_string()));
    };
    let parsed = tables
        .iter()
        .map(|(what, text)| Table2::parse(text, what))
        .collect::<Result<Vec<_>>>()?;
    let (points, fp) = parsed[0].title(first_name)?;
    let mut shards: Vec<Option<&str>> = Vec::new();
    let mut n_shards = None;
    let mut lines: Vec<Option<String>> = vec![None; points];
    for ((what, _), t) in tables.iter().zip(&parsed) {
        let (p, f) = t.title(what)?;
        if f != fp || p != points || t.header != parsed[0].header {
            return Err(table_error(format!("merge: {what} is a shard of another sweep (fingerprint {f}, {p} points) than {first_name} (fingerprint {fp}, {points} points): the scenario text, the --vary list or the options differ")));
        }
        let (k, n) = t.shard().unwrap_or((1, 1));
        match n_shards {
            None => {
                n_shards = Some(n);
                shards = vec![None; n];
            }
            Some(m) if m != n => return Err(table_error(format!("merge: {what} is shard {k}/{n} but {first_name} is one of {m} shards; give the shards of one --shard K/N run"))),
            _ => {}
        }
        if !(1..=n).contains(&k) {
            return Err(table_error(format!("merge: {what} says it is shard {k}/{n}")));
        }
        if let Some(other) = shards[k - 1] {
            return Err(table_error(format!("merge: {what} and {other} are both shard {k}/{n}")));
        }
        shards[k - 1] = Some(what);
        for (c, line) in &t.rows {
            let i: usize = c[0]
                .parse()
                .ok()
                .filter(|&i| i < points && i % n == k - 1)
                .ok_or_else(|| table_error(format!("merge: {what}: point {} is not a point of shard {k}/{n}", c[0])))?;
            if lines[i].replace(line.clone()).is_some() {
                return Err(table_error(format!("merge: {what}: point {i} appears twice")));
            }
        }
    }
    let n = n_shards.unwrap_or(1);
    let missing: Vec<String> = (1..=n)
        .filter(|k| shards[k - 1].is_none())
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(table_error(format!(
            "merge: shard {} missing; give every shard's directory",
            missing.join(", ")
        )));
    }
    let incomplete: Vec<usize> = (0..points).filter(|&i| lines[i].is_none()).collect();
    if let Some(i) = incomplete.first() {
        return Err(table_error(format!("merge: {} of the {points} points have no row (the first is point {i}): a shard's table is incomplete; run that shard again", incomplete.len())));
    }
    let lines: Vec<String> = lines.into_iter().flatten().collect();
    Ok(table_text(
        &parsed[0].comments[0],
        None,
        &parsed[0].header.join(","),
        &lines,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A float cell is `{:?}`'s text byte for byte, also where ryu's own text differs
    /// (1e-5 <= |v| < 1e-4, exact ties), and for the random values a SPEC draws.
    #[test]
    fn float_cells_are_debug_text() {
        let mut values = crate::app::float_text::DEBUG_TEXT_CASES.to_vec();
        values.push(6.0);
        for v in spec_values("random(-1e-4, 1e-4, 200, 3)").unwrap() {
            values.push(v.as_float().unwrap());
        }
        for v in values {
            assert_eq!(value_text(&Value::Float(v)), format!("{v:?}"));
        }
    }

    #[test]
    fn specs() {
        let f = |s: &str| spec_values(s).map(|v| v.iter().map(value_text).collect::<Vec<_>>().join(" "));
        assert_eq!(f("6:10:3").unwrap(), "6.0 8.0 10.0");
        assert_eq!(f("0.1:0.3:3").unwrap(), "0.1 0.2 0.3");
        assert_eq!(f("2:2:1").unwrap(), "2.0");
        assert_eq!(f("[1, 2.5, \"shortest\"]").unwrap(), "1 2.5 \"shortest\"");
        assert_eq!(f("[[-2.0], [-3.0]]").unwrap(), "[-2.0] [-3.0]");
        let r = spec_values("random(1, 2, 4, 7)").unwrap();
        assert_eq!(r.len(), 4);
        assert!(r
            .iter()
            .all(|v| matches!(v, Value::Float(x) if (1.0..=2.0).contains(x))));
        assert_eq!(r, spec_values("random(1, 2, 4, 7)").unwrap());
        assert_ne!(r, spec_values("random(1, 2, 4, 8)").unwrap());
        for (bad, why) in [
            ("1:2:0", "no values"),
            ("[]", "no values"),
            ("1:2:1", "ambiguous"),
            ("1:x:3", "not a number"),
            ("random(2, 1, 3, 1)", "above"),
            ("random(1, 2, 3)", "four arguments"),
            ("7", "write a:b:k"),
        ] {
            let e = spec_values(bad).unwrap_err();
            assert!(e.contains(why), "{bad}: {e}");
        }
    }

    #[test]
    fn values_take_the_kind_of_the_field() {
        let text = include_str!("../../../scenarios/gravity-optimised.toml");
        let o = Options {
            robust: false,
            quick: false,
            seed: 1,
        };
        let vary = ["plan.optimize.extra=2:4:3".to_string(), "duration=[8, 9.5]".to_string()];
        let sw = Sweep::new("g.toml", text, &vary, o, 100).unwrap();
        assert_eq!(sw.len(), 6);
        assert_eq!(sw.vary[0].values, [2, 3, 4].map(Value::Integer));
        assert_eq!(sw.vary[1].field, "plan.duration");
        assert_eq!(sw.vary[1].values, [8.0, 9.5].map(Value::Float));
        // the first field slowest
        assert_eq!(sw.point(1), [&Value::Integer(2), &Value::Float(9.5)]);
        assert_eq!(sw.shard(2, 4), [1, 5]);
        assert!(sw.point_text(5).unwrap().contains("extra = 4"));
        let e = Sweep::new("g.toml", text, &[vary[0].clone(), vary[0].clone()], o, 100).unwrap_err();
        assert!(e.to_string().contains("already varied"), "{e}");
    }

    #[test]
    fn cells_undo_quoting() {
        let line = format!("1,{},{}", quoted("[1.0, 2.0]"), quoted("say \"x\""));
        assert_eq!(cells(&line), ["1", "[1.0, 2.0]", "say \"x\""]);
    }
}
