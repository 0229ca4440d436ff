fn main() {
    let config = rollgrasp_study::StudyConfig::default();
    for arg in std::env::args().skip(1) {
        let i: u64 = arg.parse().unwrap();
        let t = rollgrasp_study::trial_scene(&config, i);
        let mut scene = t.scene.clone();
        scene.sensing.noise = rollgrasp_sim::Noise::new(0.0, 0.0);
        let text = ron::ser::to_string_pretty(&scene, ron::ser::PrettyConfig::default()).unwrap();
        std::fs::write(format!("/tmp/miss/{i}.ron"), text).unwrap();
    }
}
