//! Draws docs/figures/model-frames.svg: the cross-section model at an illustrative pose
//! (angles exaggerated, not a rest pose) with the project's frames and sign conventions.
//! The positions come from the model itself (`Robot::centroids`).
//!
//! cargo run -p antisway-model --example frames_svg > docs/figures/model-frames.svg
use antisway_model::{Robot, Vec2};
use std::f64::consts::PI;
use std::fmt::Write;

const SCALE: f64 = 420.0; // px per m
const CX: f64 = 330.0; // px of the line O
const CY: f64 = 150.0;

fn px(p: Vec2) -> (f64, f64) {
    (CX + SCALE * p.x, CY - SCALE * p.y)
}

struct Svg(String);

impl Svg {
    fn line(&mut self, a: Vec2, b: Vec2, style: &str) {
        let ((x1, y1), (x2, y2)) = (px(a), px(b));
        writeln!(
            self.0,
            r#"<line x1="{x1:.1}" y1="{y1:.1}" x2="{x2:.1}" y2="{y2:.1}" {style}/>"#
        )
        .unwrap();
    }
    fn arrow(&mut self, a: Vec2, b: Vec2, colour: &str) {
        self.line(
            a,
            b,
            &format!(r#"stroke="{colour}" stroke-width="2" marker-end="url(#head-{colour})""#),
        );
    }
    fn dot(&mut self, p: Vec2, r: f64, fill: &str) {
        let (x, y) = px(p);
        writeln!(
            self.0,
            r#"<circle cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="{fill}" stroke="black"/>"#
        )
        .unwrap();
    }
    fn text(&mut self, p: Vec2, dx: f64, dy: f64, s: &str, colour: &str) {
        let (x, y) = px(p);
        writeln!(
            self.0,
            r#"<text x="{:.1}" y="{:.1}" font-family="DejaVu Sans, sans-serif" font-size="15" fill="{colour}">{s}</text>"#,
            x + dx,
            y + dy
        )
        .unwrap();
    }
    /// Arc about `c` of radius `r` (m) from world angle a0 to a1 (rad, CCW from +x).
    fn arc(&mut self, c: Vec2, r: f64, a0: f64, a1: f64, colour: &str, head: bool) {
        let n = 40;
        let pts: Vec<String> = (0..=n)
            .map(|i| {
                let a = a0 + (a1 - a0) * i as f64 / n as f64;
                let (x, y) = px(Vec2::new(c.x + r * a.cos(), c.y + r * a.sin()));
                format!("{x:.1},{y:.1}")
            })
            .collect();
        let marker = if head {
            format!(r#" marker-end="url(#head-{colour})""#)
        } else {
            String::new()
        };
        writeln!(
            self.0,
            r#"<polyline points="{}" fill="none" stroke="{colour}" stroke-width="1.6"{marker}/>"#,
            pts.join(" ")
        )
        .unwrap();
    }
}

fn angle_of(v: Vec2) -> f64 {
    v.y.atan2(v.x)
}

fn main() {
    let r = Robot::paper();
    let pose = antisway_model::Pose {
        forearm_pitch: 25f64.to_radians(),
        rear_pitch: 50f64.to_radians(),
        body_tilt: 12f64.to_radians(),
    };
    let c = r.centroids(&pose);
    let phi = pose.body_tilt;
    let o = Vec2::new(0.0, 0.0);
    let (a, b) = (c.arm_joint, c.control_box);
    let mut s = Svg(String::new());
    let (w, h) = (720.0, 600.0);
    writeln!(
        s.0,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}">"#
    )
    .unwrap();
    s.0.push_str("<defs>");
    for colour in [
        "black",
        "crimson",
        "royalblue",
        "darkgreen",
        "darkorange",
        "purple",
    ] {
        write!(s.0, r#"<marker id="head-{colour}" markerWidth="10" markerHeight="8" refX="9" refY="4" orient="auto"><path d="M0,0 L10,4 L0,8 z" fill="{colour}"/></marker>"#).unwrap();
    }
    s.0.push_str("</defs>\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n");
    // The line's vertical plane and the axes.
    s.line(
        Vec2::new(0.0, 0.3),
        Vec2::new(0.0, -0.95),
        r#"stroke="grey" stroke-dasharray="6,5""#,
    );
    s.arrow(o, Vec2::new(0.16, 0.0), "black");
    s.arrow(o, Vec2::new(0.0, 0.16), "black");
    s.text(Vec2::new(0.16, 0.0), 4.0, 5.0, "x", "black");
    s.text(Vec2::new(0.0, 0.16), 6.0, 0.0, "y", "black");
    // Links: forearm O–A, box arm A–B, rear arm A–G, and the box itself.
    s.line(o, a, r#"stroke="black" stroke-width="5""#);
    s.line(a, c.rear_wheel, r#"stroke="dimgrey" stroke-width="5""#);
    s.line(a, b, r#"stroke="black" stroke-width="3""#);
    let up = Vec2::new(-phi.sin(), phi.cos()); // the box's up axis
    let side = Vec2::new(phi.cos(), phi.sin());
    let corner =
        |u: f64, v: f64| Vec2::new(b.x + u * side.x + v * up.x, b.y + u * side.y + v * up.y);
    let box_pts: Vec<String> = [(-0.12, -0.07), (0.12, -0.07), (0.12, 0.07), (-0.12, 0.07)]
        .iter()
        .map(|&(u, v)| {
            let (x, y) = px(corner(u, v));
            format!("{x:.1},{y:.1}")
        })
        .collect();
    writeln!(
        s.0,
        r#"<polygon points="{}" fill="lightsteelblue" fill-opacity="0.5" stroke="steelblue"/>"#,
        box_pts.join(" ")
    )
    .unwrap();
    // The box's up axis through B and A, extended (the reference for θ1, θ5 and φ).
    let ext = |p: Vec2, k: f64| Vec2::new(p.x + k * up.x, p.y + k * up.y);
    s.line(
        ext(b, -0.08),
        ext(a, 0.36),
        r#"stroke="steelblue" stroke-dasharray="3,4""#,
    );
    // O–B (l8) and the body offset δ.
    s.line(o, b, r#"stroke="crimson" stroke-dasharray="8,4""#);
    s.line(
        b,
        Vec2::new(b.x, b.y - 0.13),
        r#"stroke="crimson" stroke-dasharray="2,3""#,
    );
    s.arrow(
        Vec2::new(0.0, b.y - 0.12),
        Vec2::new(b.x, b.y - 0.12),
        "crimson",
    );
    s.text(
        Vec2::new(0.0, b.y - 0.12),
        8.0,
        6.0,
        "δ > 0 (δ = −x_B)",
        "crimson",
    );
    s.text(Vec2::new(0.75 * b.x, 0.75 * b.y), 8.0, 0.0, "l8", "crimson");
    // β at O, from straight down to OB.
    s.arc(o, 0.42, -PI / 2.0, angle_of(b), "crimson", true);
    s.text(Vec2::new(0.0, -0.42), 4.0, 20.0, "β", "crimson");
    // φ at B: from the vertical to the box's up axis, counter-clockwise positive.
    s.line(
        b,
        Vec2::new(b.x, b.y + 0.2),
        r#"stroke="purple" stroke-dasharray="2,3""#,
    );
    s.arc(b, 0.09, PI / 2.0, angle_of(up), "purple", true);
    s.text(
        Vec2::new(b.x, b.y + 0.09),
        -92.0,
        12.0,
        "φ (CCW +)",
        "purple",
    );
    // θ1 and θ5 at A: from the box's up axis, clockwise positive.
    let to_o = Vec2::new(-a.x, -a.y);
    let to_g = Vec2::new(c.rear_wheel.x - a.x, c.rear_wheel.y - a.y);
    s.arc(a, 0.14, angle_of(up), angle_of(to_o), "royalblue", true);
    let polar = |p: Vec2, r: f64, ang: f64| Vec2::new(p.x + r * ang.cos(), p.y + r * ang.sin());
    let mid1 = 0.5 * (angle_of(up) + angle_of(to_o));
    s.text(polar(a, 0.15, mid1), -78.0, 0.0, "θ1 (CW +)", "royalblue");
    s.arc(a, 0.24, angle_of(up), angle_of(to_g), "darkgreen", true);
    s.text(
        polar(a, 0.25, angle_of(to_g) + 0.05),
        6.0,
        16.0,
        "θ5 (CW +)",
        "darkgreen",
    );
    // Wind on the box: a tailwind (positive) pushes it towards −x.
    s.arrow(
        Vec2::new(b.x + 0.42, b.y),
        Vec2::new(b.x + 0.15, b.y),
        "darkorange",
    );
    s.text(
        Vec2::new(b.x + 0.42, b.y),
        -110.0,
        -10.0,
        "F_w > 0 (tailwind)",
        "darkorange",
    );
    // Friction torque of the line on the wheel, counter-clockwise positive.
    s.arc(o, 0.05, -0.3 * PI, 0.9 * PI, "darkorange", true);
    s.text(o, 24.0, -24.0, "M_f > 0 (CCW)", "darkorange");
    // Bodies, dots scaled by mass.
    let m = |kg: f64| 3.0 + 1.3 * kg.sqrt();
    s.dot(b, m(r.box_mass), "steelblue");
    s.dot(c.forearm, m(r.forearm_mass), "grey");
    s.dot(c.rear_arm, m(r.rear_arm_mass), "grey");
    s.dot(c.rear_wheel, m(r.rear_wheel_mass), "white");
    s.dot(a, 4.0, "black");
    s.dot(o, 8.0, "gold");
    s.text(o, -64.0, -12.0, "O (line)", "black");
    s.text(a, 10.0, 18.0, "A", "black");
    s.text(b, 12.0, 20.0, "B (m1)", "black");
    s.text(
        Vec2::new(a.x + 0.5 * (b.x - a.x), a.y + 0.5 * (b.y - a.y)),
        16.0,
        -6.0,
        "l1",
        "black",
    );
    s.text(Vec2::new(0.3 * a.x, 0.3 * a.y), -26.0, 0.0, "l6", "black");
    s.text(
        Vec2::new(
            a.x + 0.8 * (c.rear_wheel.x - a.x),
            a.y + 0.8 * (c.rear_wheel.y - a.y),
        ),
        12.0,
        22.0,
        "l5 = AG, l3 = AD",
        "dimgrey",
    );
    s.text(c.forearm, 10.0, 4.0, "C (m2)", "black");
    s.text(c.rear_arm, 12.0, 16.0, "D (m3)", "black");
    s.text(c.rear_wheel, 10.0, -6.0, "G (m5)", "black");
    let note = format!(
        "the paper's robot at θ1 = 25°, θ5 = 50°, φ = 12° (illustrative, not at rest): δ = {:.0} mm",
        r.body_offset(&pose) * 1e3
    );
    writeln!(
        s.0,
        r#"<text x="16" y="{}" font-family="DejaVu Sans, sans-serif" font-size="14">{note}</text>"#,
        h - 40.0
    )
    .unwrap();
    writeln!(s.0, r#"<text x="16" y="{}" font-family="DejaVu Sans, sans-serif" font-size="14">p = R(φ)·s(θ1, θ5); θ1, θ5 from the box's up axis (clockwise +); E (m4) sits at O</text>"#, h - 18.0).unwrap();
    s.0.push_str("</svg>\n");
    print!("{}", s.0);
}
