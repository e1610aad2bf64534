//! include/antisway.h is written by hand; this test keeps it the Rust ABI's. It reads the
//! crate's sources — every `#[no_mangle] extern "C" fn`, every `#[repr(C)] struct`, the
//! `LINK_*` constants — and writes a C file that the C compiler must accept against the
//! header with `-Werror`: each function assigned to a pointer of the Rust signature's C type
//! (a wrong parameter, qualifier or return type is an incompatible-pointer error), each
//! struct field's exact type (`_Generic`) and offset checked against a C mirror of the Rust
//! struct (same compiler, same layout rules as `repr(C)`), the sizes, and the constants'
//! values. A function, field or constant missing from the header fails to compile.
//!
//! (A generator such as cbindgen would write the header instead; fourteen functions and five
//! plain structs did not seem worth its build, and the header's comments are for people.)

use std::fmt::Write as _;
use std::path::Path;
use std::process::Command;

#[path = "../../antisway/tests/common/tmp_path.rs"]
mod tmp_path;
use tmp_path::TmpPath;

/// The C spelling of a Rust type of the ABI.
fn c_type(rust: &str) -> String {
    let t = rust.trim();
    if let Some(inner) = t.strip_prefix("*const ") {
        return format!("const {} *", c_type(inner));
    }
    if let Some(inner) = t.strip_prefix("*mut ") {
        return format!("{} *", c_type(inner));
    }
    match t {
        "f64" => "double".into(),
        "f32" => "float".into(),
        "u8" => "uint8_t".into(),
        "u16" => "uint16_t".into(),
        "u32" => "uint32_t".into(),
        "u64" => "uint64_t".into(),
        "i32" => "int32_t".into(),
        "usize" => "size_t".into(),
        "c_char" => "char".into(),
        "()" => "void".into(),
        camel if camel.starts_with("Antisway") => snake(camel),
        other => panic!("no C spelling for the Rust type `{other}`: add it to c_type"),
    }
}

/// AntiswayLinkMessage → antisway_link_message.
fn snake(camel: &str) -> String {
    let mut s = String::new();
    for (i, ch) in camel.chars().enumerate() {
        if ch.is_ascii_uppercase() {
            if i > 0 {
                s.push('_');
            }
            s.push(ch.to_ascii_lowercase());
        } else {
            s.push(ch);
        }
    }
    s
}

/// The crate's sources, comments and attributes other than the two we look for removed.
fn sources() -> String {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let mut text = String::new();
    for f in ["lib.rs", "link.rs"] {
        let t = std::fs::read_to_string(dir.join(f)).unwrap();
        for line in t.lines() {
            let l = line.trim();
            if l.starts_with("//") {
                continue;
            }
            // Drop trailing comments (no `//` appears inside the ABI's strings).
            let l = l.split(" //").next().unwrap();
            text.push_str(l);
            text.push('\n');
        }
    }
    text
}

/// (name, Rust type) of a parameter or a field.
type Typed = Vec<(String, String)>;

/// (name, [(parameter name, Rust type)], Rust return type) of every exported function.
fn functions(src: &str) -> Vec<(String, Typed, String)> {
    let mut out = Vec::new();
    for part in src.split("#[no_mangle]").skip(1) {
        let at = part
            .find("extern \"C\" fn ")
            .expect("#[no_mangle] on an extern \"C\" fn");
        let rest = &part[at + "extern \"C\" fn ".len()..];
        let open = rest.find('(').unwrap();
        let name = rest[..open].trim().to_string();
        let close = rest.find(')').unwrap();
        let params = rest[open + 1..close]
            .split(',')
            .map(str::trim)
            .filter(|p| !p.is_empty())
            .map(|p| {
                let (n, t) = p.split_once(':').unwrap();
                (n.trim().to_string(), t.trim().to_string())
            })
            .collect();
        let after = &rest[close + 1..rest.find('{').unwrap()];
        let ret = after
            .trim()
            .strip_prefix("->")
            .map_or("()".to_string(), |r| r.trim().to_string());
        out.push((name, params, ret));
    }
    out
}

/// (Rust name, [(field, Rust type)]) of every `#[repr(C)]` struct.
fn structs(src: &str) -> Vec<(String, Typed)> {
    let mut out = Vec::new();
    for part in src.split("#[repr(C)]").skip(1) {
        let at = part.find("pub struct ").unwrap();
        let rest = &part[at + "pub struct ".len()..];
        let open = rest.find('{').unwrap();
        let name = rest[..open].trim().to_string();
        let body = &rest[open + 1..rest.find('}').unwrap()];
        let fields = body
            .split(',')
            .map(str::trim)
            .filter(|f| !f.is_empty())
            .map(|f| {
                let f = f.strip_prefix("pub ").expect("a public field");
                let (n, t) = f.split_once(':').unwrap();
                (n.trim().to_string(), t.trim().to_string())
            })
            .collect();
        out.push((name, fields));
    }
    out
}

/// (name, value) of every `pub const LINK_…: i32`.
fn link_constants(src: &str) -> Vec<(String, String)> {
    src.lines()
        .filter_map(|l| l.strip_prefix("pub const LINK_"))
        .map(|l| {
            let (name, value) = l.split_once(": i32 =").expect("LINK_ constants are i32");
            (
                format!("ANTISWAY_LINK_{name}"),
                value.trim().trim_end_matches(';').to_string(),
            )
        })
        .collect()
}

/// The C file the header must compile with.
fn checks() -> String {
    let src = sources();
    let fns = functions(&src);
    let sts = structs(&src);
    let consts = link_constants(&src);
    // What the test must have found, so that a parser gone blind does not pass vacuously.
    assert!(fns.len() >= 14, "found {} functions", fns.len());
    assert!(sts.len() >= 5, "found {} structs", sts.len());
    assert!(consts.len() >= 14, "found {} LINK_ constants", consts.len());
    let mut c = String::from(
        "#include <stddef.h>\n#include <stdint.h>\n#include \"antisway.h\"\n\
         #define SAME_TYPE(x, T) _Generic((x), T: 1, default: 0)\n",
    );
    for (name, fields) in &sts {
        let cname = c_type(name);
        let _ = writeln!(c, "struct rust_{cname} {{");
        for (f, t) in fields {
            let _ = writeln!(c, "    {} {f};", c_type(t));
        }
        let _ = writeln!(c, "}};");
        let _ = writeln!(
            c,
            "_Static_assert(sizeof({cname}) == sizeof(struct rust_{cname}), \"{cname}: size\");"
        );
        for (f, t) in fields {
            let ct = c_type(t);
            let _ = writeln!(
                c,
                "_Static_assert(offsetof({cname}, {f}) == offsetof(struct rust_{cname}, {f}), \
                 \"{cname}.{f}: offset\");\n\
                 _Static_assert(SAME_TYPE((({cname} *)0)->{f}, {ct}), \"{cname}.{f}: type {ct}\");"
            );
        }
    }
    for (name, params, ret) in &fns {
        let ps: Vec<String> = params.iter().map(|(_, t)| c_type(t)).collect();
        let ps = if ps.is_empty() {
            "void".to_string()
        } else {
            ps.join(", ")
        };
        let _ = writeln!(c, "{} (*const check_{name})({ps}) = {name};", c_type(ret));
    }
    for (name, value) in &consts {
        let _ = writeln!(
            c,
            "_Static_assert({name} == {value}, \"{name} is {value} in Rust\");"
        );
    }
    // The fault codes, from the controller crate's own numbering.
    use antisway_control::Fault;
    for (name, fault) in [
        ("NONE", None),
        ("INVALID_MEASUREMENT", Some(Fault::InvalidMeasurement)),
        ("NON_FINITE_MEASUREMENT", Some(Fault::InvalidMeasurement)),
        ("NON_FINITE_OUTPUT", Some(Fault::NonFiniteOutput)),
        ("MISSING_PLAN", Some(Fault::MissingPlan)),
    ] {
        let v = Fault::code(fault);
        let _ = writeln!(
            c,
            "_Static_assert(ANTISWAY_FAULT_{name} == {v}, \"ANTISWAY_FAULT_{name} is {v} in Rust\");"
        );
    }
    c
}

/// Compiles `c` against the header: Ok, or the compiler's complaint.
fn compile(c: &str, name: &str) -> Result<(), String> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR"));
    let file = TmpPath::fresh("header", &format!("{name}.c"));
    std::fs::write(&file, c).unwrap();
    let out = Command::new("cc")
        .args(["-std=c11", "-Wall", "-Werror", "-fsyntax-only", "-I"])
        .arg(dir.join("include"))
        .arg(&file)
        .output()
        .expect("a C compiler `cc` (Rust's linker on Linux)");
    if out.status.success() {
        Ok(())
    } else {
        Err(String::from_utf8_lossy(&out.stderr).into_owned())
    }
}

#[test]
fn the_header_declares_the_rust_abi() {
    let c = checks();
    if let Err(e) = compile(&c, "abi") {
        panic!("include/antisway.h differs from the Rust ABI:\n{e}\n--- checks ---\n{c}");
    }
}

/// The checks catch what they are for: a parameter of the wrong type, a field the header
/// lacks and a constant of another value each fail to compile.
#[test]
fn the_checks_reject_a_drifted_header() {
    let c = checks();
    for (what, from, to) in [
        (
            "a parameter's type",
            "(*const check_antisway_controller_step)(antisway_controller *, const antisway_measurement *,",
            "(*const check_antisway_controller_step)(antisway_controller *, antisway_measurement *,",
        ),
        (
            "a field",
            "offsetof(antisway_command, fault)",
            "offsetof(antisway_command, faults)",
        ),
        (
            "a constant",
            "ANTISWAY_LINK_BAD_CRC == -5",
            "ANTISWAY_LINK_BAD_CRC == -4",
        ),
    ] {
        assert!(c.contains(from), "{what}: the checks no longer contain `{from}`");
        let drifted = c.replacen(from, to, 1);
        assert!(
            compile(&drifted, "drifted").is_err(),
            "{what}: a drifted declaration compiled"
        );
    }
}
