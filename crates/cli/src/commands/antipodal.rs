//! `rollgrasp antipodal SCENE`: every antipodal pair of the object's boundary, including pairs
//! whose chord leaves a non-convex object.

use super::{Context, Status};
use anyhow::Context as _;
use rollgrasp_geometry::antipodal_pairs;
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

/// Runs `antipodal`.
pub fn run(args: &Args, ctx: &Context) -> anyhow::Result<Status> {
    // Only the object matters, so the rest of the scene is parsed but not checked.
    let scene = Scene::load(&args.scene)?;
    let origin = args.scene.display();
    let object = scene
        .object
        .build()
        .with_context(|| format!("{origin}: field object"))?;
    let pairs = antipodal_pairs(&object).with_context(|| format!("{origin}: the object"))?;
    let json = AntipodalJson {
        pairs: pairs
            .iter()
            .map(|p| PairJson {
                s: p.s,
                s_bar: p.s_bar,
                width: p.width,
            })
            .collect(),
    };
    ctx.result(
        || {
            let mut out = format!("{} antipodal pair(s):\n", pairs.len());
            for p in &pairs {
                out += &format!(
                    "  s = {:.9}  s_bar = {:.9}  width = {:.9}\n",
                    p.s, p.s_bar, p.width
                );
            }
            out
        },
        &json,
    )?;
    Ok(Status::Success)
}
