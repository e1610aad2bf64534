//! The robot of a model as a MuJoCo model (MJCF XML), so that the same robot, friction and
//! damping can be simulated in another engine and the swing compared (`antisway mjcf`,
//! `tools/mujoco_crosscheck.py`, docs/simulator.md "Cross-check with MuJoCo").
//!
//! antisway's cross-section plane (x horizontal towards −δ, y up, the line at the origin) is
//! MuJoCo's y–z plane, the line its x axis, so a counter-clockwise rotation in antisway is a
//! positive rotation about +x. The kinematic tree, with the joints' angles equal to antisway's:
//!
//! - `forearm`: hangs from the line by the hinge `swing` (angle ψ = φ − θ1, the forearm's
//!   absolute angle, whose wheel sticks or slips on the line: `frictionloss` = the static
//!   friction torque, `damping` = swing damping + viscous friction); its centroid l7 and the
//!   arm joint A l6 below the line along the arm; the forearm wheel (m4) on the line;
//! - `box_frame`: at A, hinge `forearm_pitch` (θ1); the control box (m1, plus any payload)
//!   l1 below A, with the site `wind_point` where the scenario's wind force acts (its
//!   calibrated lever above the box centre; MJCF has no wind, a script applies the force);
//! - `rear_arm`: at A, hinge `rear_pitch` (θ5, about −x: the rear arm leans clockwise from
//!   the box's up axis for θ5 > 0, as in antisway); its centroid l3 and wheel (m5) l5 along it.
//!
//! Each link's own inertia is the model's planar one about x (the other two principal values
//! equal to it, which MuJoCo's triangle inequality allows and the planar motion never uses).
//! The pitch joints have no actuators: a script prescribes them (MuJoCo has no prescribed
//! motion), e.g. by a computed-torque servo as `tools/mujoco_crosscheck.py` does. MuJoCo's
//! dry friction has one level, so `frictionloss` is the static torque (the paper's scenarios
//! have kinetic = static), and it is a soft constraint: [`FRICTION_TIME_CONSTANT`]. No I/O.

use core::fmt::Write;

use crate::Model;

/// The time constant (s) of MuJoCo's soft dry-friction constraint on the swing hinge
/// (`solreffriction`): MuJoCo's default, 0.02 s, lets a held wheel creep; 1 ms (five of the
/// model's 0.2 ms steps, stable) holds it nearly as antisway's exact stick does.
pub const FRICTION_TIME_CONSTANT: f64 = 0.001;

/// The MJCF text of `model`'s robot (see the module docs); `name` becomes the model's name.
pub fn mjcf(model: &Model, name: &str) -> String {
    let r = &model.robot;
    let damping = model.damping + model.friction.viscous;
    let inertia = |i: f64| {
        // MuJoCo refuses a zero inertia on a body with mass: a point mass gets a tiny one.
        let i = if i > 0.0 { i } else { 1e-9 };
        format!("{i:e} {i:e} {i:e}")
    };
    let point = 1e-9;
    // The name goes into an attribute and a comment: markup characters, control characters
    // and `--` (which ends no comment but is illegal inside one, and `--set` edits put it in
    // every edited scenario's name) are replaced, so that strict XML readers take the file.
    let escaped: String = name
        .chars()
        .map(|c| match c {
            '<' | '>' | '&' | '"' => '_',
            c if c.is_control() => '_',
            c => c,
        })
        .collect::<String>()
        .replace("--", "- -");
    let mut s = String::new();
    let _ = writeln!(
        s,
        "<!-- {escaped}: written by antisway (antisway-sim::mjcf); SI units. -->"
    );
    let _ = writeln!(s, "<mujoco model=\"{escaped}\">");
    let _ = writeln!(s, "  <compiler angle=\"radian\" autolimits=\"true\"/>");
    let _ = writeln!(
        s,
        "  <option timestep=\"0.0002\" gravity=\"0 0 {:e}\" integrator=\"implicitfast\"/>",
        -r.gravity
    );
    let _ = writeln!(s, "  <worldbody>");
    let _ = writeln!(
        s,
        "    <!-- the line: the x axis; the robot hangs from it by its forearm wheel -->"
    );
    let _ = writeln!(s, "    <body name=\"forearm\" pos=\"0 0 0\">");
    let _ = writeln!(
        s,
        "      <joint name=\"swing\" type=\"hinge\" axis=\"1 0 0\" damping=\"{damping:e}\" frictionloss=\"{:e}\" solreffriction=\"{FRICTION_TIME_CONSTANT:e} 1\"/>",
        model.friction.static_torque
    );
    let _ = writeln!(
        s,
        "      <inertial pos=\"0 0 {:e}\" mass=\"{:e}\" diaginertia=\"{}\"/>",
        -r.forearm_centroid_from_line,
        r.forearm_mass,
        inertia(r.forearm_inertia)
    );
    if r.forearm_wheel_mass > 0.0 {
        let _ = writeln!(s, "      <body name=\"forearm_wheel\" pos=\"0 0 0\">");
        let _ = writeln!(
            s,
            "        <inertial pos=\"0 0 0\" mass=\"{:e}\" diaginertia=\"{}\"/>",
            r.forearm_wheel_mass,
            inertia(point)
        );
        let _ = writeln!(s, "      </body>");
    }
    let _ = writeln!(
        s,
        "      <body name=\"box_frame\" pos=\"0 0 {:e}\">",
        -r.forearm_length
    );
    let _ = writeln!(
        s,
        "        <joint name=\"forearm_pitch\" type=\"hinge\" axis=\"1 0 0\"/>"
    );
    let _ = writeln!(
        s,
        "        <body name=\"control_box\" pos=\"0 0 {:e}\">",
        -r.box_arm_length
    );
    let _ = writeln!(
        s,
        "          <inertial pos=\"0 0 0\" mass=\"{:e}\" diaginertia=\"{}\"/>",
        r.box_mass,
        inertia(r.box_inertia)
    );
    // The wind's horizontal force acts here (the model's wind lever, along the box's up axis).
    let _ = writeln!(
        s,
        "          <site name=\"wind_point\" pos=\"0 0 {:e}\"/>",
        model.wind.height_above_box
    );
    let _ = writeln!(s, "        </body>");
    let _ = writeln!(s, "        <body name=\"rear_arm\" pos=\"0 0 0\">");
    let _ = writeln!(
        s,
        "          <joint name=\"rear_pitch\" type=\"hinge\" axis=\"-1 0 0\"/>"
    );
    let _ = writeln!(
        s,
        "          <inertial pos=\"0 0 {:e}\" mass=\"{:e}\" diaginertia=\"{}\"/>",
        r.rear_arm_centroid,
        r.rear_arm_mass,
        inertia(r.rear_arm_inertia)
    );
    let _ = writeln!(
        s,
        "          <body name=\"rear_wheel\" pos=\"0 0 {:e}\">",
        r.rear_wheel_distance
    );
    let _ = writeln!(
        s,
        "            <inertial pos=\"0 0 0\" mass=\"{:e}\" diaginertia=\"{}\"/>",
        r.rear_wheel_mass,
        inertia(point)
    );
    let _ = writeln!(s, "          </body>");
    let _ = writeln!(s, "        </body>");
    let _ = writeln!(s, "      </body>");
    let _ = writeln!(s, "    </body>");
    let _ = writeln!(s, "  </worldbody>");
    let _ = writeln!(s, "</mujoco>");
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{builtin, Scenario};

    #[test]
    fn the_model_has_the_robots_numbers() {
        let m = Scenario::from_toml_str(builtin::scenario_text("paper-tail").unwrap())
            .unwrap()
            .build()
            .unwrap();
        let x = mjcf(&m, "paper-tail <x>");
        assert!(x.contains("<mujoco model=\"paper-tail _x_\">"), "{x}");
        // An edited scenario's name (`--set …`) and a control character: no `--` inside the
        // comment, which strict XML readers refuse.
        let x = mjcf(&m, "paper-calm (--set robot.gravity=9.8)\u{1}");
        let comment = &x[4..x.find("-->").unwrap()];
        assert!(!comment.contains("--"), "{comment}");
        assert!(
            x.contains("model=\"paper-calm (- -set robot.gravity=9.8)_\""),
            "{x}"
        );
        // The box's mass and drop below the arm joint, the swing's friction and damping.
        assert!(x.contains(&format!("mass=\"{:e}\"", m.robot.box_mass)));
        assert!(x.contains(&format!("pos=\"0 0 {:e}\"", -m.robot.box_arm_length)));
        assert!(x.contains(&format!("frictionloss=\"{:e}\"", m.friction.static_torque)));
        assert!(x.contains(&format!("damping=\"{:e}\"", m.damping)));
        assert_eq!(x.matches("<body ").count(), x.matches("</body>").count());
        assert_eq!(x.matches("type=\"hinge\"").count(), 3);
        assert!(x.contains(&format!(
            "<site name=\"wind_point\" pos=\"0 0 {:e}\"/>",
            m.wind.height_above_box
        )));
    }
}
