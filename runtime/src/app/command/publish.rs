//! Publishing one command's outputs into `--out` at once: its staged files renamed into place,
//! its staged figure folder moved in, and index.html rebuilt, all under the directory's lock,
//! so that concurrent runs take turns, an interrupt never lands between two of the steps, and
//! the page always lists the files beside it.

use crate::app::command::staged::{real_dir, Publish, Staged, StagedDir};
use crate::app::report::html;
use anyhow::Result;
use std::path::{Path, PathBuf};

/// Renames each staged file to `out/NAME` and, when given, moves the staged folder's files
/// into `out/FOLDER/` and rebuilds `out/index.html`, whose path it then returns.
pub(crate) fn publish(
    out: &Path,
    files: Vec<(Staged, String)>,
    folder: Option<(StagedDir, &str)>,
) -> Result<Option<PathBuf>> {
    let _turn = Publish::begin(out)?;
    for (staged, name) in files {
        staged.commit(&out.join(name))?;
    }
    match folder {
        Some((staged, name)) => {
            staged.commit_into(&real_dir(out, name)?)?;
            Ok(Some(html::rebuild(out)?))
        }
        None => Ok(None),
    }
}
