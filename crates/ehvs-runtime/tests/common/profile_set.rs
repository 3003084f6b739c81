//! Test device profiles, shared by ehvs-runtime's tests (through
//! `common`) and ehvs-cli's runtime tests (through `runtime_support`, by
//! `#[path]`): the profile text of a spec, and the set of profiles that
//! together cover every register type, word order, table and a spread of
//! unit ids. Needs nothing but std.

#![allow(dead_code)]

/// One register item of a test profile: type, word order, two raw points.
#[derive(Debug, Clone, Copy)]
pub struct Item {
    /// `i16` … `f32`.
    pub ty: &'static str,
    /// `high-first` or `low-first`.
    pub order: &'static str,
    /// Two raw points.
    pub raw: [f64; 2],
}

/// A test profile: command and flow items, the flow's table, the unit id,
/// and extra sections appended as written.
#[derive(Debug, Clone)]
pub struct Spec {
    /// The command (holding register 0; volts [-10, 10]).
    pub command: Item,
    /// The flow (register 10 of `flow_table`; lpm [-40, 40]).
    pub flow: Item,
    /// `input` or `holding`.
    pub flow_table: &'static str,
    /// Unit id.
    pub unit_id: u8,
    /// More TOML.
    pub extra: String,
}

/// Raw points that carry the native map's counts: the same information.
pub const I16_COUNTS: [f64; 2] = [-32767.0, 32767.0];
/// Offset binary: counts + 32767.
pub const OFFSET_COUNTS: [f64; 2] = [0.0, 65534.0];

/// The TOML text of `spec` at `address`.
pub fn profile_text(address: &str, spec: &Spec) -> String {
    format!(
        "[device]\nprotocol = \"tcp\"\naddress = \"{address}\"\nunit_id = {}\ntimeout_ms = 50\n\n\
         [command]\nregister = 0\ntype = \"{}\"\nword_order = \"{}\"\nraw = [{}, {}]\nvolts = [-10.0, 10.0]\n\
         min_v = -10.0\nmax_v = 10.0\nsafe_v = 0.0\n\n\
         [flow]\ntable = \"{}\"\nregister = 10\ntype = \"{}\"\nword_order = \"{}\"\nraw = [{}, {}]\nlpm = [-40.0, 40.0]\n\n{}",
        spec.unit_id,
        spec.command.ty,
        spec.command.order,
        spec.command.raw[0],
        spec.command.raw[1],
        spec.flow_table,
        spec.flow.ty,
        spec.flow.order,
        spec.flow.raw[0],
        spec.flow.raw[1],
        spec.extra
    )
}

pub fn item(ty: &'static str, order: &'static str, raw: [f64; 2]) -> Item {
    Item { ty, order, raw }
}

/// Sample counter and applied command: what slip detection needs.
pub fn alignment(table: &str, counter_ty: &str, order: &str) -> String {
    format!(
        "[sample_counter]\ntable = \"{table}\"\nregister = 20\ntype = \"{counter_ty}\"\nword_order = \"{order}\"\n\n\
         [applied_command]\ntable = \"{table}\"\nregister = 30\n"
    )
}

/// The covering set (server_profiles.rs, runtime_profiles.rs): profiles covering every type and word order of the command and the
/// flow, both tables and unit ids 0, 1, 2, 17, 247, 255. The first six
/// carry the native map's counts (the same information); the last two
/// carry volts and L/min as f32.
pub fn covering_specs() -> Vec<(&'static str, Spec, bool)> {
    let hf = "high-first";
    let lf = "low-first";
    vec![
        (
            "i16/i16 input, unit 1",
            Spec {
                command: item("i16", hf, I16_COUNTS),
                flow: item("i16", hf, I16_COUNTS),
                flow_table: "input",
                unit_id: 1,
                extra: alignment("input", "u32", hf),
            },
            true,
        ),
        (
            "u16/u16 holding, unit 17",
            Spec {
                command: item("u16", hf, OFFSET_COUNTS),
                flow: item("u16", hf, OFFSET_COUNTS),
                flow_table: "holding",
                unit_id: 17,
                extra: alignment("holding", "u16", hf),
            },
            true,
        ),
        (
            "i32 HF/i32 LF input, unit 247",
            Spec {
                command: item("i32", hf, I16_COUNTS),
                flow: item("i32", lf, I16_COUNTS),
                flow_table: "input",
                unit_id: 247,
                extra: alignment("input", "u32", lf),
            },
            true,
        ),
        (
            "i32 LF/u32 HF holding, unit 0",
            Spec {
                command: item("i32", lf, I16_COUNTS),
                flow: item("u32", hf, OFFSET_COUNTS),
                flow_table: "holding",
                unit_id: 0,
                extra: alignment("holding", "u32", hf),
            },
            true,
        ),
        (
            "u32 HF/f32 HF counts input, unit 255",
            Spec {
                command: item("u32", hf, OFFSET_COUNTS),
                flow: item("f32", hf, I16_COUNTS),
                flow_table: "input",
                unit_id: 255,
                extra: alignment("input", "u16", hf),
            },
            true,
        ),
        (
            "u32 LF/f32 LF counts holding, unit 2",
            Spec {
                command: item("u32", lf, OFFSET_COUNTS),
                flow: item("f32", lf, I16_COUNTS),
                flow_table: "holding",
                unit_id: 2,
                extra: alignment("holding", "u32", lf),
            },
            true,
        ),
        (
            "f32 HF volts/f32 HF L/min input, no counter (host clock)",
            Spec {
                command: item("f32", hf, [-10.0, 10.0]),
                flow: item("f32", hf, [-40.0, 40.0]),
                flow_table: "input",
                unit_id: 3,
                extra: String::new(),
            },
            false,
        ),
        (
            "f32 LF volts/i16 holding, watchdog register, status, u16 counter",
            Spec {
                command: item("f32", lf, [-10.0, 10.0]),
                flow: item("i16", hf, I16_COUNTS),
                flow_table: "holding",
                unit_id: 4,
                extra: "[watchdog]\nregister = 40\n\n[status]\ntable = \"input\"\nregister = 41\nrefuse = [1, 4]\n\n\
                        [sample_counter]\ntable = \"input\"\nregister = 42\ntype = \"u16\"\n"
                    .into(),
            },
            false,
        ),
    ]
}
