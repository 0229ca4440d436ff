//! Regression: noise-free scenes of the Monte Carlo study (`rollgrasp study --seed 1`, trials
//! 615, 621, 1513, 1706, 2122 and 2693) on which `Global` returned a neighbouring local
//! minimum instead of the truth. In each, one finger rolled little, so the truth's basin is a
//! thin valley narrower than a grid cell, with another minimum (cost 1e-7 to 1e-4) on the
//! valley floor 0.3 to 2 cells away: the grid node next to the truth descends into that
//! neighbour and so does the refinement. The branch and bound of the certified search finds
//! it, and so does the fine window around the best answers when the search is not certified.

use crate::common::scenes as common;
use rollgrasp_estimation::{GridOptions, LocalizeOptions, Localizer, SingleStartOptions, Strategy};
use rollgrasp_geometry::periodic_distance;
use rollgrasp_geometry::{Curve, Hand, Shape, ShapeSpec};
use rollgrasp_test_support::hands::{disk, shape};

#[allow(clippy::too_many_arguments)]
fn scene(
    description: &str,
    object: ShapeSpec,
    symmetry: usize,
    fingers: (Shape, Shape),
    initial: (f64, f64, f64, f64),
    rates: (f64, f64, f64),
    samples: usize,
) -> common::Scene {
    common::Scene {
        hand: Hand {
            object: shape(object),
            finger: fingers.0,
            finger_bar: fingers.1,
        },
        s0: initial.0,
        s0_bar: initial.1,
        u0: initial.2,
        u0_bar: initial.3,
        omega: rates.0,
        omega_bar: rates.1,
        omega_object: rates.2,
        interval: 3.0 / (samples - 1) as f64,
        count: samples,
        symmetry,
        description: description.into(),
    }
}

fn spline(points: &[(f64, f64)]) -> ShapeSpec {
    ShapeSpec::ClosedSpline {
        points: points.to_vec(),
    }
}

fn study_scenes() -> Vec<common::Scene> {
    vec![
        scene(
            "study trial 615",
            spline(&[
                (-1.9816601046523463, 0.9204498097004695),
                (-1.9089243687604223, -0.16989266053519533),
                (-1.4185737283989395, -0.9964679904862284),
                (-0.7591663223825267, -1.6344287303950416),
                (0.1632740929631886, -1.8345577370019328),
                (1.2217072229195327, -1.7392247285165836),
                (1.886729204422546, -0.8763559063887588),
                (2.0746863965106024, 0.18464534134908928),
                (1.4914178462395042, 1.0476368724908676),
                (0.692484229694111, 1.4908671354196843),
                (-0.16226049487310537, 1.8231688866054927),
                (-1.222626178860097, 1.7405329559431444),
            ]),
            1,
            (disk(0.5540882008851693), disk(0.231622111161087)),
            (
                4.343948984213215,
                11.824922815551565,
                2.0515470483647196,
                0.8720534796927466,
            ),
            (2.228127568075792, -1.6104127201535756, 0.11376782960221465),
            13,
        ),
        scene(
            "study trial 621",
            ShapeSpec::Ellipse {
                a: 1.4394617077206988,
                b: 1.035981347170806,
            },
            2,
            (
                disk(0.22194076106149954),
                shape(ShapeSpec::Ellipse {
                    a: 0.5314428711666896,
                    b: 0.4146898095045291,
                }),
            ),
            (
                0.1403286186163947,
                3.4976726744827946,
                0.10978444122939017,
                0.6211207430813112,
            ),
            (-1.3278361063489479, 0.4738441065750556, -0.5254833955154004),
            13,
        ),
        scene(
            "study trial 1513",
            ShapeSpec::Ellipse {
                a: 1.9601425440650182,
                b: 1.3633637702877486,
            },
            2,
            (disk(0.23496208834841223), disk(0.3721316805648476)),
            (
                0.08982638784495138,
                6.04214011473802,
                0.47361480532836586,
                2.2898864753092734,
            ),
            (
                -1.4829029783270067,
                -3.0484096557466422,
                -0.6940315482676791,
            ),
            16,
        ),
        scene(
            "study trial 1706",
            spline(&[
                (1.8863355975698692, 0.8775662234285803),
                (1.0563609905457327, 1.6694616216063154),
                (-0.01193574848136154, 1.6949566886362724),
                (-0.8767431599528867, 1.3433454040583903),
                (-1.567819472727556, 0.7026988686302814),
                (-1.9403540886182722, -0.2929412135179483),
                (-1.4796340039855183, -1.300464878237247),
                (-0.47320068030286244, -1.654587017021206),
                (0.46704167971761507, -1.550132841277112),
                (1.3378003128636098, -1.1428165833577528),
                (1.9183316669675239, -0.2620404079006422),
            ]),
            1,
            (
                disk(0.38827614402720956),
                shape(ShapeSpec::Ellipse {
                    a: 0.6199065324815884,
                    b: 0.47790701389146584,
                }),
            ),
            (
                9.148939241244266,
                5.538012215324011,
                0.34968689090154953,
                1.1929978744295648,
            ),
            (
                -0.27400937430730865,
                -1.929433740670395,
                -0.9263543749243994,
            ),
            19,
        ),
        scene(
            "study trial 2122",
            spline(&[
                (1.3670667830937204, 0.5003274993346034),
                (0.4985913023751196, 1.4927724172715213),
                (-0.7887071132161526, 1.216404016618969),
                (-1.4518605028757339, 0.14267238612014355),
                (-1.0663706665445405, -1.0971939748132038),
                (0.19607840316690042, -1.5424240609722388),
                (1.2771939064212339, -0.7773598404009109),
            ]),
            1,
            (disk(0.4173056522592743), disk(0.3616758219501296)),
            (
                3.9061880842874332,
                7.950825692467001,
                0.5099359390231866,
                0.9624387890971019,
            ),
            (
                0.9698380918232432,
                -1.0607343326441303,
                -0.10048850519663421,
            ),
            14,
        ),
        scene(
            "study trial 2693",
            ShapeSpec::Ellipse {
                a: 2.2032944629484525,
                b: 1.629368674339323,
            },
            2,
            (disk(0.7479757679053918), disk(0.6502928925177385)),
            (
                6.890360337795169,
                1.7250045730414882,
                1.325862992623997,
                1.2904816648744695,
            ),
            (2.8670234489317825, 2.045052133036434, 0.15922256520532851),
            11,
        ),
    ]
}

#[test]
fn global_finds_the_truth_next_to_a_neighbouring_minimum() {
    for (scene, certify) in study_scenes()
        .into_iter()
        .flat_map(|s| [(s.clone(), true), (s, false)])
    {
        let samples = common::samples(&scene).expect("a valid study scene");
        let global = Strategy::Global(GridOptions::default().with_certify(certify));
        let found = Localizer::new(LocalizeOptions::new(global))
            .expect("options")
            .localize(&scene.hand, &samples)
            .expect("localizes");
        assert_eq!(found.certificate.is_some(), certify);
        assert!(found.certificate.is_none_or(|c| c.complete));
        let l = scene.hand.object.perimeter();
        let err = common::error_to_truth(&scene, found.s0, found.s0_bar);
        assert!(
            err <= 1e-9 * l,
            "{}: Global missed the truth by {err} (L = {l}); solutions {:?}",
            scene.description,
            &found.solutions[..found.solutions.len().min(6)]
        );
        // Exact data: the answer fits exactly, and every symmetric image is reported.
        assert!(
            found.cost < 1e-20,
            "{}: cost {}",
            scene.description,
            found.cost
        );
        // Between the k images of the whole hand turned with the object and the k^2 of each
        // contact turned on its own, less the physically impossible ones.
        assert!(
            (scene.symmetry..=scene.symmetry * scene.symmetry).contains(&found.equivalent),
            "{}: {} equally good answers",
            scene.description,
            found.equivalent
        );
    }
}

/// Two nearly equal minima a fraction of a grid cell apart: the truth (cost 0) and a
/// neighbour on the valley floor costing at most 1e-4, where the costs of the grid's other
/// minima are of order 1. The test checks its premise on each scene: a local solve from one of
/// the 7 x 7 grid nodes around the truth ends in such a neighbour, less than a grid cell from
/// the truth. On at least four such scenes the certified search, which has no fine window, returns the
/// truth with a complete certificate and reports the neighbour as the next minimum.
#[test]
fn the_certified_search_tells_two_minima_a_fraction_of_a_cell_apart() {
    let mut trapped = 0;
    for scene in study_scenes() {
        let samples = common::samples(&scene).expect("a valid study scene");
        let found = Localizer::new(common::global())
            .expect("options")
            .localize(&scene.hand, &samples)
            .expect("localizes");
        let l = scene.hand.object.perimeter();
        let h = l / found.grid_size.expect("a grid ran") as f64;
        // The minima that local solves from the 7 x 7 grid nodes around the truth reach.
        let mut neighbour: Option<(f64, f64, f64)> = None;
        for k in 0..49 {
            let node = (
                ((scene.s0 / h).round() + (k % 7) as f64 - 3.0) * h,
                ((scene.s0_bar / h).round() + (k / 7) as f64 - 3.0) * h,
            );
            let single = Strategy::SingleStart(SingleStartOptions::new(Some(node), 0));
            let reached = Localizer::new(LocalizeOptions::new(single))
                .expect("options")
                .localize(&scene.hand, &samples)
                .expect("localizes");
            let apart = common::error_to_truth(&scene, reached.s0, reached.s0_bar);
            if apart > 1e-6 * l && apart < h && reached.cost <= 1e-4 {
                neighbour = Some((reached.s0, reached.s0_bar, apart));
            }
        }
        let Some((n0, n1, apart)) = neighbour else {
            continue;
        };
        trapped += 1;
        let certificate = found.certificate.expect("certified");
        assert!(
            certificate.complete,
            "{}: {certificate:?}",
            scene.description
        );
        let err = common::error_to_truth(&scene, found.s0, found.s0_bar);
        assert!(
            err <= 1e-9 * l,
            "{}: missed the truth by {err}",
            scene.description
        );
        let neighbour_reported = found.solutions.iter().any(|p| {
            periodic_distance(p.s0, n0, l) <= 1e-6 * l
                && periodic_distance(p.s0_bar, n1, l) <= 1e-6 * l
        });
        assert!(
            neighbour_reported,
            "{}: the neighbour at ({}, {}), {:.2} cells from the truth, is not among {:?}",
            scene.description,
            n0,
            n1,
            apart / h,
            found.solutions
        );
    }
    assert!(trapped >= 4, "only {trapped} scenes hold the trap");
}
