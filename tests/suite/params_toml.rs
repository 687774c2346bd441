//! Parameter sets: exact built-in values, derived inverse inertia, TOML loading and clear errors.

use flyonic::sim::params::{CrazyflieParams, ParamSet, VtolParams};
use flyonic::Mat3;

#[test]
fn built_in_values_are_the_spec_values() {
    let cf = CrazyflieParams::crazyflie();
    assert_eq!(cf.thrust.a, 2.130295 * 1e-11);
    assert_eq!(cf.thrust.c, 5.484560e-4 * 1.0);
    assert_eq!(cf.body.mass(), 0.028);
    assert_eq!(cf.body.inertia()[(2, 2)], 29.261652 * 1e-6);
    assert_eq!(cf.body.rotation_damping().x, 1e-8);
    let un = CrazyflieParams::crazyflie_uncorrected();
    assert_eq!(un.thrust.a, 2.130295 * 10e-11);
    assert_eq!(un.body.inertia()[(0, 1)], 0.830806 * 1e-5);
    assert_eq!(un.body.rotation_damping().z, 1e-7);
    let eth = VtolParams::eth_vtol();
    assert_eq!(eth.body.inertia()[(1, 1)], 2.32e-3);
    assert_eq!(eth.f_max, 1.2);
}

#[test]
fn inverse_inertia_is_derived() {
    for body in [CrazyflieParams::crazyflie().body, VtolParams::eth_vtol().body] {
        let e = body.inertia() * body.inertia_inv() - Mat3::identity();
        assert!(e.amax() < 1e-12, "J·J⁻¹ − I = {e}");
    }
}

#[test]
fn toml_round_trip_and_override() {
    let eth = VtolParams::eth_vtol();
    let text = toml::to_string(&eth).unwrap();
    let back = VtolParams::from_toml_str(&text, "roundtrip").unwrap();
    assert_eq!(back, eth);
    assert!(
        !text.contains("inertia_inv"),
        "inverse inertia must never be written by hand"
    );

    let heavier = eth
        .overridden_by_toml("f_max = 2.0\n[body]\nmass = 0.2\n", "patch")
        .unwrap();
    assert_eq!(heavier.f_max, 2.0);
    assert_eq!(heavier.body.mass(), 0.2);
    assert_eq!(heavier.body.inertia(), eth.body.inertia());
}

fn err(text: &str) -> String {
    VtolParams::eth_vtol()
        .overridden_by_toml(text, "user.toml")
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_values_name_field_and_value() {
    let e = err("[body]\nmass = -1.0\n");
    assert!(e.contains("mass") && e.contains("-1"), "{e}");
    let e = err("f_min = 2.0\n");
    assert!(e.contains("f_min") && e.contains("f_max"), "{e}");
    let e = err("[body]\ninertia = [[1.0, 0.5, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]\n");
    assert!(e.contains("inertia[0][1]") && e.contains("symmetric"), "{e}");
    let e = err("[body]\ninertia = [[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, 1.0]]\n");
    assert!(e.contains("positive definite"), "{e}");
    let e = err("kp1 = nan\n");
    assert!(e.contains("kp1") && e.contains("finite"), "{e}");
    let e = err("no_such_key = 1.0\n");
    assert!(e.contains("no_such_key"), "{e}");
    let e = err("f_max = \"big\"\n");
    assert!(e.contains("f_max") || e.contains("string"), "{e}");
}
