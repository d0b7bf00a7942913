//! `xynr export SCENARIO --lang c|rust|mjcf|urdf --out DIR`: the scenario's nominal plan, robot
//! parameters, gains and initial ζ as `DIR/xynr_plan_NAME.h` or `DIR/xynr_plan_NAME.rs`
//! (`crate::plan::export`), for the on-board tracker (docs/firmware.md); or the whole robot as
//! `DIR/NAME.xml` (MuJoCo) or `DIR/NAME.urdf` (`crate::model::describe`, and
//! `crate::model::describe_serial` for a base of three or more joints).

use std::fs;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

use super::{load, resolve_line};
use crate::app::resolve::Resolved;
use crate::app::scenario::Scenario;
use crate::error::num;
use crate::maps::state_jet_len;
use crate::model::describe::Description;
use crate::model::describe_serial::SerialDescription;
use crate::model::state::Layout;
use crate::plan::export::Export;
use crate::sim::gains::gains_from_poles;

/// The language of the export.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Lang {
    /// A C header for `xynr_nN_tracker_init`.
    C,
    /// A Rust module of `const` items for `generated::Tracker::new`.
    Rust,
    /// The whole robot as a MuJoCo model (`NAME.xml`: arm with inertia, passive chain, motors).
    Mjcf,
    /// The whole robot as URDF (`NAME.urdf`).
    Urdf,
}

/// `xynr export FILE --lang c|rust --out DIR`.
#[derive(clap::Args)]
pub struct Args {
    /// The scenario TOML file.
    pub file: PathBuf,
    /// c (a header for xynr_nN_tracker), rust (a const module for generated::Tracker), or the
    /// whole robot as mjcf (MuJoCo) or urdf.
    #[arg(long, value_enum, default_value = "c")]
    pub lang: Lang,
    /// mjcf/urdf only: move every passive hinge this far (m) along its link from the centre of
    /// percussion, to model a real hinge (the controller still assumes the ideal one).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub hinge_offset: f64,
    /// Output directory.
    #[arg(long, default_value = "out")]
    pub out: PathBuf,
}

/// Resolves the scenario (its plan checked for feasibility, as `xynr run` does) and writes it.
pub fn main(args: Args) -> Result<()> {
    let resolved = resolve_line(&load(&args.file)?)?;
    let path = match args.lang {
        Lang::Mjcf | Lang::Urdf => export_robot(&resolved.scenario, args.lang, args.hinge_offset, &args.out)?,
        _ if args.hinge_offset != 0.0 => bail!("--hinge-offset applies to --lang mjcf or urdf only"),
        _ => export(&resolved, args.lang, &args.out)?,
    };
    println!("wrote {}", path.display());
    Ok(())
}

/// Writes the export of `resolved` for `lang` into `out`; returns the file written. The file is
/// staged beside its destination and renamed into place, so a failed export leaves an earlier
/// one intact; a symbolic link at the destination is refused rather than followed or replaced.
pub fn export(resolved: &Resolved, lang: Lang, out: &Path) -> Result<PathBuf> {
    let sc = &resolved.scenario;
    let n = sc.robot.n();
    // the robot descriptions (mjcf, urdf) need no emitted module
    if matches!(lang, Lang::C | Lang::Rust) && !generated::SHIPPED.contains(&n) {
        let how = match lang {
            Lang::C => format!(
                "emit one with `cargo run -p codegen -- --n {n}` and rebuild, and the C tracker the header is for with `cargo run -p codegen -- --n {n} --lang c`"
            ),
            _ => format!(
                "emit one with `cargo run -p codegen -- --n {n}` (it writes generated/src/n{n}.rs, the module generated::Tracker uses) and rebuild"
            ),
        };
        bail!(
            "scenario {}: n = {n} has no emitted module (shipped: {:?}); {how}",
            sc.name,
            generated::SHIPPED
        );
    }
    let gains = gains_from_poles(&resolved.tracking.poles, state_jet_len(n))?;
    let e = Export {
        name: &sc.name,
        robot: &sc.robot,
        plan: &resolved.plan,
        gains: &gains,
        zeta0: &sc.start[Layout::new(n).zeta()],
        arm: match sc.arm {
            Some(a) => Some(a.on_board(sc.base.two("xynr export")?)),
            None => None,
        },
        serial: match sc.base.serial() {
            Some(s) => Some((s.base.on_board()?, s.phi.unwrap_or(0.0))),
            None => None,
        },
        serial_masses: sc.base.serial().and_then(|s| s.inertia.as_ref()).map(|w| w.on_board()),
    };
    let (text, name) = match lang {
        Lang::C => (e.c_header(), e.file_name("c")),
        Lang::Rust => (e.rust_module(), e.file_name("rust")),
        Lang::Mjcf | Lang::Urdf => return export_robot(sc, lang, 0.0, out),
    };
    refuse_other_scenarios_file(&out.join(&name), &sc.name)?;
    write_staged(out, &name, &text)
}

/// Writes the whole robot of `sc` as MJCF (`NAME.xml`) or URDF (`NAME.urdf`) into `out`, with
/// every passive hinge moved by `hinge_offset` (m) from its centre of percussion. (The command
/// resolves the scenario first, so that an infeasible plan is refused before its robot is
/// written; the description itself needs no plan.)
pub fn export_robot(sc: &Scenario, lang: Lang, hinge_offset: f64, out: &Path) -> Result<PathBuf> {
    let shortest = sc.robot.l()[..sc.robot.n() - 1]
        .iter()
        .copied()
        .fold(f64::INFINITY, f64::min);
    // the offset models a real hinge's error: below -shortest a hinge would pass its link's own
    // joint, and an offset of a whole spacing already doubles a link's hinge distance, far
    // beyond any hinge's error (a robot that different is its own scenario, with its own links)
    if !(hinge_offset.is_finite() && hinge_offset > -shortest && hinge_offset <= shortest) {
        bail!(
            "--hinge-offset {}: must be a finite distance (m) above minus the shortest joint spacing ({} m) and at most that spacing (an offset models a hinge's error; a whole spacing already doubles a link's hinge distance); give a smaller --hinge-offset, or change the scenario's links for another robot",
            num(hinge_offset),
            num(shortest)
        );
    }
    if let Some(serial) = sc.base.serial() {
        // the links' masses where the scenario gives them (`[robot.base.jointK]`); without them
        // the arm is massless in xynr and the description writes stand-in bodies (describe_serial)
        let d = SerialDescription {
            name: &sc.name,
            robot: &sc.robot,
            base: &serial.base,
            arm: serial.inertia.as_ref(),
            torque_limits: None,
            hinge_offset,
        };
        return write_robot(sc, lang, out, d.mjcf(), d.urdf());
    }
    let Some(arm) = &sc.arm else {
        bail!(
            "scenario {}: the exported robot needs the arm's masses (a simulator has no massless bodies): give robot.base.joint1.mass and robot.base.joint2.mass (with com and inertia for a revolute joint)",
            sc.name
        );
    };
    let d = Description {
        name: &sc.name,
        robot: &sc.robot,
        base: sc.base.two("xynr export")?,
        arm,
        joint_limits: sc.joint_limits,
        torque_limits: None,
        hinge_offset,
    };
    write_robot(sc, lang, out, d.mjcf(), d.urdf())
}

/// Writes the MJCF (`NAME.xml`) or the URDF (`NAME.urdf`) as `lang` asks.
fn write_robot(sc: &Scenario, lang: Lang, out: &Path, mjcf: String, urdf: String) -> Result<PathBuf> {
    let (text, name) = match lang {
        Lang::Urdf => (urdf, format!("{}.urdf", sc.name)),
        _ => (mjcf, format!("{}.xml", sc.name)),
    };
    write_staged(out, &name, &text)
}

/// Writes `text` as `out/name`, staged beside it and renamed into place.
fn write_staged(out: &Path, name: &str, text: &str) -> Result<PathBuf> {
    fs::create_dir_all(out).with_context(|| format!("cannot create output directory {}", out.display()))?;
    let dest = out.join(name);
    if fs::symlink_metadata(&dest).is_ok_and(|m| m.file_type().is_symlink()) {
        bail!(
            "{} is a symbolic link: refusing to write through it; remove it or choose another --out",
            dest.display()
        );
    }
    // a unique staged name renamed into place (never a fixed name another run could share)
    crate::app::command::staged::write_bytes(&dest, text.as_bytes())?;
    Ok(dest)
}

/// Several scenario names map to one file name (`arm-v1`, `arm v1` and `arm_v1` all export to
/// `xynr_plan_arm_v1.h`: the name must become a C and Rust identifier). An existing export of
/// another scenario at `dest` is therefore refused rather than replaced; the banner every export
/// opens with names its scenario. A file without that banner was not written by `xynr export`
/// from a scenario, and is replaced as before.
fn refuse_other_scenarios_file(dest: &Path, name: &str) -> Result<()> {
    let Ok(text) = fs::read(dest) else {
        return Ok(());
    };
    let head = String::from_utf8_lossy(&text[..text.len().min(4096)]).into_owned();
    let Some(other) = crate::plan::export::exported_from(&head) else {
        return Ok(());
    };
    if other != name {
        bail!(
            "{} holds the export of scenario `{other}`, and scenario `{name}` exports to the same file (both names become the identifier `{}`): refusing to replace it; rename one of the scenarios, or export into another --out",
            dest.display(),
            crate::plan::export::ident(name)
        );
    }
    Ok(())
}
