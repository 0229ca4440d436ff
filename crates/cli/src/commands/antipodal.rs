//! `rollgrasp antipodal SCENE`: every antipodal pair of the object's boundary, including pairs
//! whose chord leaves a non-convex object.

use super::{Context, Status};
use anyhow::Context as _;
use rollgrasp_geometry::{GeometryError, Shape, antipodal_pairs};
use rollgrasp_sim::Scene;
use std::path::PathBuf;

/// Arguments of `antipodal`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene file (RON): only its object is used.
    pub scene: PathBuf,
}

/// What `antipodal --format json` prints.
#[derive(Debug, Clone, serde::Serialize)]
pub struct AntipodalJson {
    /// Every antipodal pair, in the library's order.
    pub pairs: Vec<PairJson>,
}

/// One antipodal pair: two boundary positions whose normals are opposite along their chord.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct PairJson {
    /// The first position, in `[0, L)`.
    pub s: f64,
    /// The second position, in `[0, L)`.
    pub s_bar: f64,
    /// The chord's length.
    pub width: f64,
}

/// Every antipodal pair of `object`, in the library's order, as `antipodal` prints them (a
/// disk is an error: it has a continuum of pairs).
pub fn pairs(object: &Shape) -> Result<Vec<PairJson>, GeometryError> {
    Ok(antipodal_pairs(object)?
        .iter()
        .map(|p| PairJson {
            s: p.s,
            s_bar: p.s_bar,
            width: p.width,
        })
        .collect())
}

/// The text lines of `pairs`: a count, then one indented line per pair.
pub fn pairs_text(pairs: &[PairJson]) -> String {
    let mut out = format!("{} antipodal pair(s):\n", pairs.len());
    for p in pairs {
        out += &format!(
            "  s = {:.9}  s_bar = {:.9}  width = {:.9}\n",
            p.s, p.s_bar, p.width
        );
    }
    out
}

/// Runs `antipodal`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<Status> {
    // Only the object matters, so the rest of the scene is parsed but not checked.
    let scene = Scene::load(&args.scene)?;
    let origin = args.scene.display();
    let object = scene
        .object
        .build()
        .with_context(|| format!("{origin}: field object"))?;
    let json = AntipodalJson {
        pairs: pairs(&object).with_context(|| format!("{origin}: the object"))?,
    };
    ctx.result(|| pairs_text(&json.pairs), &json)?;
    Ok(Status::Success)
}
