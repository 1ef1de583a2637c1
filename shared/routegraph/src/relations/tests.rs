//! Hand-computed values. A direction's score is ½^((d/h)²), d the angle off β and h half its
//! sector, which is how the figures below were worked out.

use super::*;

fn close(a: f64, b: f64) {
    assert!((a - b).abs() < 1e-6, "{a} is not {b}");
}

#[test]
fn a_direction_scores_one_at_its_angle_one_half_on_its_border() {
    let ego = [0.0, 0.0, 0.0];
    let at = |deg: f64| [deg.to_radians().cos(), deg.to_radians().sin()];
    close(nat_lang_dir(ego, at(45.0), NatLangDir::FRONT_LEFT), 1.0);
    close(nat_lang_dir(ego, at(22.5), NatLangDir::FRONT_LEFT), 0.5);
    close(nat_lang_dir(ego, at(0.0), NatLangDir::FRONT_LEFT), 0.0625);
    close(nat_lang_dir(ego, at(45.0), NatLangDir::LEFT), 0.5);
    close(nat_lang_dir(ego, at(0.0), NatLangDir::LEFT), 0.0625);
    // 2-clock: ahead is the border between left and right.
    close(nat_lang_dir(ego, at(0.0), NatLangDir::side(true)), 0.5);
    close(nat_lang_dir(ego, at(-90.0), NatLangDir::side(true)), 0.0625);
    close(
        nat_lang_dir(ego, at(-170.0), NatLangDir::BACK),
        0.5f64.powf((10.0f64 / 45.0).powi(2)),
    );
    // 12-clock: 2 o'clock is 60° right; 1 o'clock is 15° (its border) from half past one.
    close(
        nat_lang_dir(ego, at(-60.0), NatLangDir::clock(2).unwrap()),
        1.0,
    );
    close(
        nat_lang_dir(ego, at(-45.0), NatLangDir::clock(1).unwrap()),
        0.5,
    );
    close(
        nat_lang_dir(ego, at(90.0), NatLangDir::clock(9).unwrap()),
        1.0,
    );
    close(
        nat_lang_dir(ego, at(0.0), NatLangDir::clock(12).unwrap()),
        1.0,
    );
    assert_eq!(NatLangDir::clock(0), None);
    assert_eq!(NatLangDir::clock(13), None);
}

#[test]
fn directions_are_seen_from_the_heading_and_across_the_back() {
    // Facing +y, (-1, 0) is on the left and (0, -1) behind, whichever way the angle wraps.
    let ego = [0.0, 0.0, FRAC_PI_2];
    close(nat_lang_dir(ego, [-1.0, 0.0], NatLangDir::LEFT), 1.0);
    close(
        nat_lang_dir(ego, [-1.0, 0.0], NatLangDir::RIGHT),
        0.5f64.powi(16),
    );
    close(nat_lang_dir(ego, [0.0, -1.0], NatLangDir::BACK), 1.0);
    close(
        nat_lang_dir([0.0, 0.0, 3.0], [-1.0, -0.1], NatLangDir::FRONT),
        {
            let d = angle_between((-0.1f64).atan2(-1.0), 3.0);
            0.5f64.powf((d / FRAC_PI_4).powi(2))
        },
    );
}

#[test]
fn the_ternary_direction_takes_its_heading_from_ego_to_the_referent() {
    // "The door left of the lift": ego looks north at the lift; the door is west of it.
    let (ego, lift) = ([0.0, 0.0], [0.0, 5.0]);
    close(
        nat_lang_dir_of(ego, lift, [-1.0, 5.0], NatLangDir::LEFT),
        1.0,
    );
    close(
        nat_lang_dir_of(ego, lift, [1.0, 5.0], NatLangDir::RIGHT),
        1.0,
    );
    close(
        nat_lang_dir_of(ego, lift, [1.0, 5.0], NatLangDir::LEFT),
        0.5f64.powi(16),
    );
    // Seen from the other side, left and right swap.
    close(
        nat_lang_dir_of([0.0, 10.0], lift, [1.0, 5.0], NatLangDir::LEFT),
        1.0,
    );
}

#[test]
fn a_turn_is_scored_by_the_angle_between_the_segments() {
    close(turn(0.0, FRAC_PI_2, NatLangDir::LEFT), 1.0);
    close(turn(0.0, FRAC_PI_2, NatLangDir::RIGHT), 0.5f64.powi(16));
    close(turn(0.0, 0.0, NatLangDir::FRONT), 1.0);
    close(turn(PI, -FRAC_PI_2, NatLangDir::LEFT), 1.0);
}

#[test]
fn through_scores_the_length_after_the_circle_between_the_landmarks() {
    let (a, b) = ([-0.5, 0.0], [0.5, 0.0]);
    // Leaves χ (radius 0.5 m) at (0, 0.5): λ = 2.5 m.
    close(
        through(&[[0.0, -3.0], [0.0, 3.0]], a, b),
        (-2.5f64 / 2.0).exp(),
    );
    close(through(&[[0.0, -3.0], [0.0, 0.0]], a, b), 1.0);
    // Bent route: into χ, out along x, then 1 m more north.
    let bent = [[0.0, -2.0], [0.0, 0.0], [2.0, 0.0], [2.0, 1.0]];
    close(through(&bent, a, b), (-2.5f64 / 2.0).exp());
    // Negative control: a route beside the door never enters χ.
    close(through(&[[2.0, -3.0], [2.0, 3.0]], a, b), 0.0);
}

#[test]
fn out_of_needs_a_start_inside_and_an_end_outside() {
    let room = [[-2.0, -2.0], [2.0, -2.0], [2.0, 2.0], [-2.0, 2.0]];
    close(out_of(&[[0.0, 0.0], [5.0, 0.0]], &room), (-1.5f64).exp());
    close(out_of(&[[0.0, 0.0], [2.5, 0.0]], &room), (-0.25f64).exp());
    close(out_of(&[[3.0, 0.0], [5.0, 0.0]], &room), 0.0);
    close(out_of(&[[0.0, 0.0], [1.0, 0.0]], &room), 0.0);
    // Out and back in again is not out of it.
    close(out_of(&[[0.0, 0.0], [5.0, 0.0], [1.0, 1.0]], &room), 0.0);
}

#[test]
fn after_scores_the_length_past_the_landmark() {
    let lift = [0.0, 0.0];
    close(after(&[[-3.0, 0.5], [3.0, 0.5]], lift), (-1.5f64).exp());
    close(after(&[[-3.0, 0.5], [0.0, 0.5]], lift), 1.0);
    close(after(&[[-3.0, 2.0], [3.0, 2.0]], lift), 0.0);
}

#[test]
fn along_is_the_share_of_the_route_in_the_region() {
    let corridor = [[0.0, -1.0], [10.0, -1.0], [10.0, 1.0], [0.0, 1.0]];
    close(along(&[[-5.0, 0.0], [5.0, 0.0]], &corridor), 0.5);
    close(along(&[[1.0, 0.0], [9.0, 0.0], [9.0, 0.5]], &corridor), 1.0);
    close(along(&[[1.0, 5.0], [9.0, 5.0]], &corridor), 0.0);
    close(along(&[[1.0, 0.0]], &corridor), 0.0);
}

#[test]
fn between_is_a_gaussian_of_the_distance_from_the_landmarks_line() {
    let (a, b) = ([0.0, 0.0], [4.0, 0.0]);
    close(between([2.0, 0.0], a, b), 1.0);
    close(between([2.0, 2.0], a, b), (-0.5f64).exp());
    close(between([6.0, 0.0], a, b), (-0.5f64).exp());
    // Landmarks close together: c is at least 0.5 m.
    close(between([0.0, 0.5], [0.0, 0.0], [0.2, 0.0]), (-0.5f64).exp());
}

#[test]
fn pass_by_and_pass_on_need_the_route_to_go_on_past_the_landmark() {
    let route = [[-3.0, 0.0], [3.0, 0.0]];
    close(pass_by(&route, [0.0, 1.0]), 1.0);
    close(pass_by(&route, [0.0, 2.0]), (-0.5f64).exp());
    close(pass_by(&[[-3.0, 0.0], [0.0, 0.0]], [0.0, 1.0]), 0.0);
    close(pass_on(&route, [0.0, 1.0], true), 1.0);
    close(pass_on(&route, [0.0, 1.0], false), 0.0625);
    close(pass_on(&route, [0.0, -2.0], false), (-0.5f64).exp());
}

#[test]
fn until_is_the_chance_that_the_candidate_is_the_ith() {
    // Candidate 0.8, one of the two before it: 0.9·0.9 + 0.1·0.1 = 0.82.
    close(until(&[0.9, 0.1, 0.8], 2), 0.8 * 0.82);
    close(until(&[0.9, 0.8], 1), 0.8 * 0.1);
    close(until(&[0.1, 0.8], 1), 0.8 * 0.9);
    close(until(&[0.7], 1), 0.7);
    close(until(&[0.9, 0.8], 3), 0.0);
    close(until(&[0.9, 0.8], 0), 0.0);
    close(until(&[], 1), 0.0);
}

#[test]
fn until_equals_the_sum_over_the_subsets() {
    // Eq. 6 written out: every subset of i places containing the candidate.
    let fr = [0.3, 0.9, 0.05, 0.6, 0.75, 0.2, 0.95];
    for i in 1..=fr.len() {
        let n = fr.len();
        let mut sum = 0.0;
        for mask in 0u32..(1 << n) {
            if mask.count_ones() as usize != i || mask & (1 << (n - 1)) == 0 {
                continue;
            }
            sum += (0..n)
                .map(|l| match mask & (1 << l) != 0 {
                    true => fr[l],
                    false => 1.0 - fr[l],
                })
                .product::<f64>();
        }
        close(until(&fr, i), sum);
    }
}
