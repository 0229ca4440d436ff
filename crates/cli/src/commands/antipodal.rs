//! `rollgrasp antipodal SCENE`: every antipodal pair of the object's boundary (CONTRACT
//! section 5), including pairs whose chord leaves a non-convex object.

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
    let json = serde_json::json!({
        "pairs": pairs.iter().map(|p| serde_json::json!({
            "s": p.s, "s_bar": p.s_bar, "width": p.width,
        })).collect::<Vec<_>>(),
    });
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
