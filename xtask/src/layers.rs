//! `cargo xtask layers`: the layer diagram of `docs/architecture.md` is true of the code.
//!
//! The diagram is the first ```` ```text ```` block under the heading `## Layers` of
//! `docs/architecture.md`. Each of its lines is one layer, the top line the highest; a crate's
//! layer is the line that names it, and two crates on one line are siblings. The check reads
//! the diagram from the document, so the document and the check cannot drift apart, and reads
//! the dependency graph from `cargo metadata --format-version 1 --all-features` (normal
//! dependencies only: dev and build dependencies do not reach a downstream crate). It fails,
//! naming the path through the graph, when:
//!
//! * a crate depends on a crate of its own layer or of a layer above it;
//! * a library crate (every crate of the diagram but [`EDGE`]), or a crate beside the layers
//!   ([`BESIDE`]), depends directly or transitively on one of [`EDGE_ONLY`];
//! * a crate other than [`BINDINGS`] (and `xtask`) depends directly or transitively on one of
//!   [`BINDINGS_ONLY`];
//! * [`DOWNSTREAM_EXAMPLE`] depends on other workspace crates than [`DOWNSTREAM_LAYERS`];
//! * a workspace crate is neither in the diagram nor beside it, or the diagram names a crate
//!   twice or a crate the workspace does not have.
//!
//! `cargo metadata` resolves features for the whole workspace at once, so a shared dependency
//! may show edges that only the command line's features turn on. The check can therefore only
//! err on the strict side: a crate that passes does not pull in what it must not.

use serde_json::Value;
use std::collections::{BTreeMap, BTreeSet, VecDeque};
use std::fmt;
use std::path::{Path, PathBuf};

/// The crate at the top of the diagram: the command line, the only crate that may use
/// [`EDGE_ONLY`].
pub const EDGE: &str = "rollgrasp-cli";

/// What only the command line may depend on: argument parsing, plotting, images, dynamic
/// errors, progress bars, and the command line itself.
pub const EDGE_ONLY: [&str; 6] = [
    "clap",
    "plotters",
    "image",
    "anyhow",
    "indicatif",
    "rollgrasp-cli",
];

/// The crate of the Python bindings, beside the command line at the top: the only crate that
/// may use [`BINDINGS_ONLY`].
pub const BINDINGS: &str = "rollgrasp-python";

/// What only the Python bindings may depend on: the Python interface and numpy's.
pub const BINDINGS_ONLY: [&str; 3] = ["pyo3", "numpy", "rollgrasp-python"];

/// The crate with no code that asks for the workspace's dependency features: beside the
/// layers, and the one crate beside them that [`BINDINGS`] (and `xtask`) may depend on, since
/// neither is published.
pub const BUILD_FEATURES: &str = "rollgrasp-build-features";

/// Workspace crates outside the diagram, each with the workspace crates it may depend on
/// (normal dependencies; `None`: any). They must not pull in [`EDGE_ONLY`] either, except
/// `xtask`, which is project tooling.
pub const BESIDE: [(&str, Option<&[&str]>); 4] = [
    ("rollgrasp-test-support", Some(&["rollgrasp-geometry"])),
    (BUILD_FEATURES, Some(&[])),
    (DOWNSTREAM_EXAMPLE, Some(&DOWNSTREAM_LAYERS)),
    ("xtask", None),
];

/// The crate that shows a downstream project depending on two layers only.
pub const DOWNSTREAM_EXAMPLE: &str = "rollgrasp-example-downstream";

/// The workspace crates [`DOWNSTREAM_EXAMPLE`] depends on, all of them.
pub const DOWNSTREAM_LAYERS: [&str; 2] = ["rollgrasp-geometry", "rollgrasp-estimation"];

/// Why the check could not run, or what it found.
#[derive(Debug)]
pub enum LayerError {
    /// A file could not be read.
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        error: std::io::Error,
    },
    /// `cargo metadata` did not run or did not succeed.
    Metadata(String),
    /// The document has no diagram where the check looks, or the diagram is malformed.
    Diagram(String),
    /// The code does not match the diagram: one line per violation.
    Violations(Vec<String>),
}

impl fmt::Display for LayerError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            LayerError::Io { path, error } => write!(f, "{}: {error}", path.display()),
            LayerError::Metadata(why) => write!(f, "cargo metadata: {why}"),
            LayerError::Diagram(why) => write!(f, "docs/architecture.md: {why}"),
            LayerError::Violations(v) => {
                writeln!(
                    f,
                    "the dependencies do not match the layers of docs/architecture.md:"
                )?;
                for line in v {
                    writeln!(f, "  {line}")?;
                }
                Ok(())
            }
        }
    }
}

impl std::error::Error for LayerError {}

/// The normal-dependency graph of the workspace, by package name.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Graph {
    /// The workspace's own crates.
    pub members: BTreeSet<String>,
    /// Each crate's normal dependencies (every crate of the resolved graph, not only members).
    pub edges: BTreeMap<String, BTreeSet<String>>,
}

impl Graph {
    /// The graph of `cargo metadata --format-version 1` output.
    ///
    /// # Errors
    /// [`LayerError::Metadata`] when the document lacks the fields the check reads.
    pub fn from_metadata(metadata: &Value) -> Result<Graph, LayerError> {
        let missing = |what: &str| LayerError::Metadata(format!("no {what} in its output"));
        let mut names = BTreeMap::new();
        for package in metadata["packages"].as_array().ok_or(missing("packages"))? {
            let id = package["id"].as_str().ok_or(missing("package id"))?;
            let name = package["name"].as_str().ok_or(missing("package name"))?;
            names.insert(id.to_string(), name.to_string());
        }
        let name_of = |id: &str| {
            names
                .get(id)
                .cloned()
                .ok_or_else(|| LayerError::Metadata(format!("unknown package id {id}")))
        };
        let mut graph = Graph::default();
        for id in metadata["workspace_members"]
            .as_array()
            .ok_or(missing("workspace_members"))?
        {
            graph
                .members
                .insert(name_of(id.as_str().ok_or(missing("member id"))?)?);
        }
        let nodes = metadata["resolve"]["nodes"]
            .as_array()
            .ok_or(missing("resolve.nodes"))?;
        for node in nodes {
            let from = name_of(node["id"].as_str().ok_or(missing("node id"))?)?;
            let targets = graph.edges.entry(from).or_default();
            for dep in node["deps"].as_array().ok_or(missing("node deps"))? {
                let kinds = dep["dep_kinds"].as_array().ok_or(missing("dep_kinds"))?;
                // `kind` is null for a normal dependency, "dev" or "build" otherwise.
                if kinds.iter().any(|k| k["kind"].is_null()) {
                    let pkg = dep["pkg"].as_str().ok_or(missing("dep pkg"))?;
                    targets.insert(name_of(pkg)?);
                }
            }
        }
        Ok(graph)
    }

    /// The crates `from` reaches through normal dependencies (itself excluded), each with the
    /// crate it was first reached from, for [`Graph::path`].
    fn reach(&self, from: &str) -> BTreeMap<String, String> {
        let mut parent = BTreeMap::new();
        let mut queue = VecDeque::from([from.to_string()]);
        while let Some(crate_name) = queue.pop_front() {
            for dep in self.edges.get(&crate_name).into_iter().flatten() {
                if dep != from && !parent.contains_key(dep) {
                    parent.insert(dep.clone(), crate_name.clone());
                    queue.push_back(dep.clone());
                }
            }
        }
        parent
    }

    /// How many crates `from` pulls in through normal dependencies, itself excluded.
    pub fn closure_size(&self, from: &str) -> usize {
        self.reach(from).len()
    }

    /// `from -> ... -> to` along the first path found, if `to` is reachable.
    fn path(reach: &BTreeMap<String, String>, from: &str, to: &str) -> Option<String> {
        let mut chain = vec![to.to_string()];
        let mut at = to;
        while at != from {
            at = reach.get(at)?;
            chain.push(at.to_string());
        }
        chain.reverse();
        Some(chain.join(" -> "))
    }
}

/// The diagram's layers, top first: the workspace crates each line names.
///
/// # Errors
/// [`LayerError::Diagram`] when there is no `## Layers` heading with a text block under it,
/// or the block names a crate twice.
pub fn diagram_layers(
    doc: &str,
    members: &BTreeSet<String>,
) -> Result<Vec<Vec<String>>, LayerError> {
    let mut lines = doc.lines().skip_while(|l| l.trim() != "## Layers");
    if lines.next().is_none() {
        return Err(LayerError::Diagram("no `## Layers` heading".into()));
    }
    let mut lines = lines
        .take_while(|l| !l.starts_with("## "))
        .skip_while(|l| l.trim() != "```text");
    if lines.next().is_none() {
        return Err(LayerError::Diagram(
            "no ```text block under `## Layers`".into(),
        ));
    }
    let mut seen = BTreeSet::new();
    let mut layers = Vec::new();
    for line in lines.take_while(|l| l.trim() != "```") {
        let mut layer = Vec::new();
        for word in line.split(|c: char| !(c.is_ascii_alphanumeric() || c == '-' || c == '_')) {
            if members.contains(word) {
                if !seen.insert(word.to_string()) {
                    return Err(LayerError::Diagram(format!(
                        "the layer diagram names {word} twice"
                    )));
                }
                layer.push(word.to_string());
            }
        }
        if !layer.is_empty() {
            layers.push(layer);
        }
    }
    if layers.is_empty() {
        return Err(LayerError::Diagram(
            "the layer diagram names no workspace crate".into(),
        ));
    }
    Ok(layers)
}

/// Every way `graph` breaks the rules of the module documentation for `layers` (top first).
pub fn violations(graph: &Graph, layers: &[Vec<String>]) -> Vec<String> {
    let mut found = Vec::new();
    // Higher number = higher layer.
    let rank: BTreeMap<&str, usize> = layers
        .iter()
        .rev()
        .enumerate()
        .flat_map(|(r, layer)| layer.iter().map(move |c| (c.as_str(), r)))
        .collect();
    let beside: BTreeMap<&str, Option<&[&str]>> = BESIDE.into_iter().collect();
    for member in &graph.members {
        if !rank.contains_key(member.as_str()) && !beside.contains_key(member.as_str()) {
            found.push(format!(
                "{member} is a workspace crate but neither in the layer diagram nor beside it"
            ));
        }
    }
    for name in rank.keys().chain(beside.keys()) {
        if !graph.members.contains(*name) {
            found.push(format!(
                "{name} is placed in the layers but is not a workspace crate"
            ));
        }
    }
    for member in &graph.members {
        let deps = graph.edges.get(member).cloned().unwrap_or_default();
        let workspace_deps: Vec<&String> =
            deps.iter().filter(|d| graph.members.contains(*d)).collect();
        if let Some(&own) = rank.get(member.as_str()) {
            for dep in &workspace_deps {
                match rank.get(dep.as_str()) {
                    None if member == BINDINGS && dep.as_str() == BUILD_FEATURES => {}
                    Some(&r) if r < own => {}
                    Some(&r) if r == own => found.push(format!(
                        "{member} depends on {dep}, beside it in the same layer"
                    )),
                    Some(_) => found.push(format!("{member} depends on {dep}, a layer above it")),
                    None => found.push(format!(
                        "{member} depends on {dep}, which is outside the layers"
                    )),
                }
            }
        }
        if let Some(Some(allowed)) = beside.get(member.as_str()) {
            for dep in &workspace_deps {
                if !allowed.contains(&dep.as_str()) {
                    found.push(format!(
                        "{member} depends on {dep}; it may depend on {} only",
                        allowed.join(" and ")
                    ));
                }
            }
            if member == DOWNSTREAM_EXAMPLE {
                for layer in DOWNSTREAM_LAYERS {
                    if !deps.contains(layer) {
                        found.push(format!("{member} does not depend on {layer}"));
                    }
                }
            }
        }
        if member != BINDINGS && member != "xtask" {
            let reach = graph.reach(member);
            for banned in BINDINGS_ONLY {
                if let Some(path) = Graph::path(&reach, member, banned) {
                    found.push(format!(
                        "{member} pulls in {banned}, which only {BINDINGS} may use: {path}"
                    ));
                }
            }
        }
        let library = member != EDGE && rank.contains_key(member.as_str());
        let guarded = matches!(beside.get(member.as_str()), Some(Some(_)));
        if library || guarded {
            let reach = graph.reach(member);
            for banned in EDGE_ONLY {
                if let Some(path) = Graph::path(&reach, member, banned) {
                    found.push(format!(
                        "{member} pulls in {banned}, which only {EDGE} may use: {path}"
                    ));
                }
            }
        }
    }
    found
}

/// What a passing check saw: each workspace crate with how many crates it pulls in through
/// normal dependencies, layer by layer from the top, then the crates beside the layers.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Summary {
    /// `(layer number from the top, crate, crates it pulls in)`; the crates beside the layers
    /// have no layer number.
    pub crates: Vec<(Option<usize>, String, usize)>,
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (layer, name, count) in &self.crates {
            let layer = layer.map_or_else(|| "beside".to_string(), |l| format!("layer {l}"));
            writeln!(f, "{layer:>8}  {name:<30} {count:>4} crates")?;
        }
        Ok(())
    }
}

/// Runs `cargo metadata` in `root` and returns its graph.
///
/// # Errors
/// [`LayerError::Metadata`] when cargo cannot run or fails.
pub fn workspace_graph(root: &Path) -> Result<Graph, LayerError> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let output = std::process::Command::new(cargo)
        .current_dir(root)
        .args(["metadata", "--format-version", "1", "--all-features"])
        .output()
        .map_err(|e| LayerError::Metadata(format!("cannot run cargo: {e}")))?;
    if !output.status.success() {
        return Err(LayerError::Metadata(
            String::from_utf8_lossy(&output.stderr).trim().to_string(),
        ));
    }
    let metadata: Value = serde_json::from_slice(&output.stdout)
        .map_err(|e| LayerError::Metadata(format!("its output is not JSON: {e}")))?;
    Graph::from_metadata(&metadata)
}

/// The whole check on the workspace at `root`.
///
/// # Errors
/// As [`workspace_graph`] and [`diagram_layers`]; [`LayerError::Violations`] lists every
/// rule broken.
pub fn check(root: &Path) -> Result<Summary, LayerError> {
    let graph = workspace_graph(root)?;
    let path = root.join("docs/architecture.md");
    let doc = std::fs::read_to_string(&path).map_err(|error| LayerError::Io { path, error })?;
    let layers = diagram_layers(&doc, &graph.members)?;
    let found = violations(&graph, &layers);
    if !found.is_empty() {
        return Err(LayerError::Violations(found));
    }
    let mut crates: Vec<(Option<usize>, String, usize)> = layers
        .iter()
        .enumerate()
        .flat_map(|(l, layer)| layer.iter().map(move |c| (Some(l), c.clone())))
        .map(|(l, c)| {
            let n = graph.closure_size(&c);
            (l, c, n)
        })
        .collect();
    for (name, _) in BESIDE {
        crates.push((None, name.to_string(), graph.closure_size(name)));
    }
    Ok(Summary { crates })
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "# Architecture\n\n## Layers\n\nProse naming rollgrasp-cli is not read.\n\n```text\n   rollgrasp-cli\n        |\n   rollgrasp-sim         (the procedure)\n    /       \\\nrollgrasp-kinematics   rollgrasp-estimation\n        \\   /\n   rollgrasp-geometry\n```\n\n## Next\n";

    fn graph(edges: &[(&str, &str)]) -> Graph {
        let members = [
            "rollgrasp-cli",
            "rollgrasp-sim",
            "rollgrasp-kinematics",
            "rollgrasp-estimation",
            "rollgrasp-geometry",
            "rollgrasp-test-support",
            BUILD_FEATURES,
            DOWNSTREAM_EXAMPLE,
            "xtask",
        ];
        let mut g = Graph {
            members: members.iter().map(|m| m.to_string()).collect(),
            edges: BTreeMap::new(),
        };
        for (from, to) in edges {
            g.edges
                .entry(from.to_string())
                .or_default()
                .insert(to.to_string());
        }
        g
    }

    /// The layering of [`DOC`], kept: each crate on what is below it.
    fn sound() -> Vec<(&'static str, &'static str)> {
        vec![
            ("rollgrasp-cli", "rollgrasp-sim"),
            ("rollgrasp-cli", "clap"),
            ("rollgrasp-sim", "rollgrasp-kinematics"),
            ("rollgrasp-sim", "rollgrasp-estimation"),
            ("rollgrasp-kinematics", "rollgrasp-geometry"),
            ("rollgrasp-estimation", "rollgrasp-geometry"),
            ("rollgrasp-geometry", "nalgebra"),
            ("rollgrasp-test-support", "rollgrasp-geometry"),
            (DOWNSTREAM_EXAMPLE, "rollgrasp-geometry"),
            (DOWNSTREAM_EXAMPLE, "rollgrasp-estimation"),
            ("xtask", "rollgrasp-sim"),
            ("xtask", "serde_json"),
        ]
    }

    fn layers_of(doc: &str) -> Vec<Vec<String>> {
        diagram_layers(doc, &graph(&[]).members).expect("a diagram")
    }

    #[test]
    fn the_diagram_is_read_line_by_line_top_first() {
        let layers = layers_of(DOC);
        assert_eq!(
            layers,
            [
                vec!["rollgrasp-cli"],
                vec!["rollgrasp-sim"],
                vec!["rollgrasp-kinematics", "rollgrasp-estimation"],
                vec!["rollgrasp-geometry"],
            ]
        );
        let twice = DOC.replace("(the procedure)", "(not rollgrasp-geometry)");
        let e = diagram_layers(&twice, &graph(&[]).members).expect_err("named twice");
        assert!(e.to_string().contains("twice"), "{e}");
        let e = diagram_layers("# Architecture\n", &graph(&[]).members).expect_err("none");
        assert!(e.to_string().contains("## Layers"), "{e}");
    }

    #[test]
    fn only_unpublished_crates_may_depend_on_the_build_features() {
        let mut edges = sound();
        edges.push(("xtask", BUILD_FEATURES));
        let found = violations(&graph(&edges), &layers_of(DOC));
        assert_eq!(found, Vec::<String>::new());
        edges.push(("rollgrasp-sim", BUILD_FEATURES));
        let found = violations(&graph(&edges), &layers_of(DOC));
        assert_eq!(
            found,
            ["rollgrasp-sim depends on rollgrasp-build-features, which is outside the layers"]
        );
    }

    #[test]
    fn a_sound_graph_passes() {
        let found = violations(&graph(&sound()), &layers_of(DOC));
        // test-support, the example and xtask are beside the layers, not missing from them.
        assert_eq!(found, Vec::<String>::new());
    }

    #[test]
    fn upward_and_sibling_dependencies_are_named() {
        let mut edges = sound();
        edges.push(("rollgrasp-geometry", "rollgrasp-kinematics"));
        edges.push(("rollgrasp-estimation", "rollgrasp-kinematics"));
        let found = violations(&graph(&edges), &layers_of(DOC));
        assert!(
            found.contains(
                &"rollgrasp-geometry depends on rollgrasp-kinematics, a layer above it".to_string()
            ),
            "{found:?}"
        );
        assert!(
            found.contains(
                &"rollgrasp-estimation depends on rollgrasp-kinematics, beside it in the same layer"
                    .to_string()
            ),
            "{found:?}"
        );
    }

    #[test]
    fn the_command_lines_dependencies_are_refused_below_it_with_the_path() {
        let mut edges = sound();
        edges.push(("nalgebra", "some-crate"));
        edges.push(("some-crate", "indicatif"));
        let found = violations(&graph(&edges), &layers_of(DOC));
        let want = "rollgrasp-geometry pulls in indicatif, which only rollgrasp-cli may use: \
                    rollgrasp-geometry -> nalgebra -> some-crate -> indicatif";
        assert!(found.contains(&want.to_string()), "{found:?}");
        // Every crate above geometry pulls it in too, except the command line itself.
        assert!(
            found
                .iter()
                .any(|f| f.starts_with("rollgrasp-sim pulls in indicatif"))
        );
        assert!(found.iter().any(|f| f.starts_with(DOWNSTREAM_EXAMPLE)));
        assert!(!found.iter().any(|f| f.starts_with("rollgrasp-cli ")));
        assert!(!found.iter().any(|f| f.starts_with("xtask ")));
    }

    #[test]
    fn the_python_interface_is_refused_outside_the_bindings_with_the_path() {
        let doc = DOC.replace(
            "   rollgrasp-cli\n",
            "   rollgrasp-cli   rollgrasp-python\n",
        );
        let mut g = graph(&sound());
        g.members.insert(BINDINGS.to_string());
        for (from, to) in [
            (BINDINGS, "rollgrasp-sim"),
            (BINDINGS, "pyo3"),
            (BINDINGS, "numpy"),
            ("numpy", "pyo3"),
        ] {
            g.edges
                .entry(from.to_string())
                .or_default()
                .insert(to.to_string());
        }
        let layers = layers_of_members(&doc, &g);
        assert_eq!(layers[0], ["rollgrasp-cli", BINDINGS]);
        assert_eq!(violations(&g, &layers), Vec::<String>::new());
        // numpy reached from a library crate, and the command line on the bindings.
        g.edges
            .entry("rollgrasp-estimation".to_string())
            .or_default()
            .insert("numpy".to_string());
        g.edges
            .entry("rollgrasp-cli".to_string())
            .or_default()
            .insert(BINDINGS.to_string());
        let found = violations(&g, &layers);
        let want = "rollgrasp-estimation pulls in pyo3, which only rollgrasp-python may use: \
                    rollgrasp-estimation -> numpy -> pyo3";
        assert!(found.contains(&want.to_string()), "{found:?}");
        assert!(
            found.contains(
                &"rollgrasp-cli depends on rollgrasp-python, beside it in the same layer"
                    .to_string()
            ),
            "{found:?}"
        );
        assert!(
            found
                .iter()
                .any(|f| f.starts_with("rollgrasp-cli pulls in rollgrasp-python")),
            "{found:?}"
        );
        assert!(!found.iter().any(|f| f.starts_with("rollgrasp-python ")));
    }

    fn layers_of_members(doc: &str, g: &Graph) -> Vec<Vec<String>> {
        diagram_layers(doc, &g.members).expect("a diagram")
    }

    #[test]
    fn the_downstream_example_depends_on_its_two_layers_only() {
        let mut edges = sound();
        edges.push((DOWNSTREAM_EXAMPLE, "rollgrasp-kinematics"));
        edges.retain(|e| *e != (DOWNSTREAM_EXAMPLE, "rollgrasp-estimation"));
        let found = violations(&graph(&edges), &layers_of(DOC));
        assert!(
            found.contains(&format!(
                "{DOWNSTREAM_EXAMPLE} depends on rollgrasp-kinematics; it may depend on \
                 rollgrasp-geometry and rollgrasp-estimation only"
            )),
            "{found:?}"
        );
        assert!(
            found.contains(&format!(
                "{DOWNSTREAM_EXAMPLE} does not depend on rollgrasp-estimation"
            )),
            "{found:?}"
        );
    }

    #[test]
    fn a_crate_missing_from_the_diagram_is_named() {
        let mut g = graph(&sound());
        g.members.insert("rollgrasp-new".to_string());
        let found = violations(&g, &layers_of(DOC));
        assert_eq!(
            found,
            ["rollgrasp-new is a workspace crate but neither in the layer diagram nor beside it"]
        );
    }

    #[test]
    fn metadata_is_read_with_normal_dependencies_only() {
        let metadata = serde_json::json!({
            "packages": [
                {"id": "a 1", "name": "a"}, {"id": "b 1", "name": "b"}, {"id": "c 1", "name": "c"}
            ],
            "workspace_members": ["a 1"],
            "resolve": {"nodes": [
                {"id": "a 1", "deps": [
                    {"name": "b", "pkg": "b 1", "dep_kinds": [{"kind": null, "target": null}]},
                    {"name": "c", "pkg": "c 1", "dep_kinds": [{"kind": "dev", "target": null}]}
                ]},
                {"id": "b 1", "deps": []},
                {"id": "c 1", "deps": []}
            ]}
        });
        let g = Graph::from_metadata(&metadata).expect("reads");
        assert_eq!(g.members, BTreeSet::from(["a".to_string()]));
        assert_eq!(g.edges["a"], BTreeSet::from(["b".to_string()]));
        assert_eq!(g.closure_size("a"), 1);
        let e = Graph::from_metadata(&serde_json::json!({})).expect_err("empty");
        assert!(e.to_string().contains("packages"), "{e}");
    }
}
