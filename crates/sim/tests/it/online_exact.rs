//! The online localizer on noise-free data must leave a wrong basin as soon as the data do.
//!
//! Without a noise model the residual variance is estimated from the cost itself, so a test
//! for a jump of the warm-started cost must not add that variance to its threshold, or on
//! exact data no jump can ever be seen. On this scene (a nearly half-turn-symmetric spline
//! from the online study) the global search at the fourth sample settles in a wrong basin; its
//! cost grows by four orders of magnitude at the fifth sample, and the localizer must see the
//! jump, leave the basin and become certain of the truth.

use rollgrasp_geometry::periodic_distance;
use rollgrasp_sim::{Scene, StopOptions, sense_until_certain};

const SCENE: &str = r#"Scene(
    name: "random17",
    object: ClosedSpline(points: [(1.6672391895074485, 0.0), (1.4629906262893793, 0.8446580319100722),
        (0.9080330889148928, 1.5727594449543016), (1.1779087125314753e-16, 1.9236709120565723),
        (-0.9568077153548488, 1.6572395760684993), (-1.552804091633056, 0.896511860303097),
        (-1.673397593413585, 2.0493210064748308e-16), (-1.4525797945921022, -0.8386473354271609),
        (-0.9049538869618252, -1.567426110724822), (-3.555809078219755e-16, -1.9356923050223938),
        (0.9598869173079175, -1.6625729102979783), (1.5423932599357781, -0.890501163820187)]),
    fingers: (Disk(radius: 0.4), Disk(radius: 0.4)),
    initial: (s: 10.311402686685591, s_bar: 17.27689768631352, u: 0.0, u_bar: 0.0, theta_object: 0.0),
    motion: Prescribed(omega: Constant(-0.9331156102426108), omega_bar: Constant(-1.0458147618640163),
        omega_object: Constant(0.03199901578107822)),
    sensing: (duration: 3.0, interval: 0.16666666666666666, noise: (u: 0.0, theta: 0.0), seed: 17),
)"#;

#[test]
fn exact_data_leave_a_wrong_basin_and_become_certain() -> Result<(), Box<dyn std::error::Error>> {
    let experiment = Scene::parse(SCENE, "online_exact.rs")?.build("online_exact.rs")?;
    let options = StopOptions {
        tolerance: 1e-3,
        offsets: false,
        ..StopOptions::default()
    };
    let run = sense_until_certain(&experiment, &options)?;
    assert!(
        run.certain,
        "never certain after {} samples: {:?}",
        run.samples(),
        run.estimate
    );
    let estimate = run.estimate.ok_or("no estimate")?;
    let truth = run.truth.samples.first().ok_or("no truth")?;
    let l = run.truth.perimeter;
    // The object is only nearly symmetric, so the exact data single out the truth itself.
    let error = periodic_distance(estimate.s0, truth.s, l).max(periodic_distance(
        estimate.s0_bar,
        truth.s_bar,
        l,
    ));
    assert!(
        error < 1e-6 * l,
        "certain at an answer {error} from the truth"
    );
    // The jump at the fifth sample sends the localizer to the global search at once; a
    // localizer that missed the jump never has the truth as its estimate at all.
    let first_right = run
        .updates
        .iter()
        .position(|u| {
            u.estimate.is_some_and(|e| {
                periodic_distance(e.s0, truth.s, l).max(periodic_distance(e.s0_bar, truth.s_bar, l))
                    < 1e-6 * l
            })
        })
        .ok_or("the truth was never the estimate")?;
    assert!(
        first_right < 8,
        "the truth became the estimate only at sample {}",
        first_right + 1
    );
    Ok(())
}
