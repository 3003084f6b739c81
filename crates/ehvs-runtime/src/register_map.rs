//! ehvs's own Modbus register map (the *native* map): the built-in device
//! profile of the rig server ([`crate::server`]) and of `--modbus ADDR`,
//! expressed through the same types as any other profile
//! ([`native_profile`], the file `profiles/ehvs-native.toml`), plus the
//! device-information block that identifies an ehvs rig.
#![doc = ""]
// The map itself is REGISTERS.md, its one description (the README links to it).
#![doc = include_str!("../REGISTERS.md")]

use ehvs_core::actuator::Dac16;

use crate::profile::DeviceProfile;

/// Unit id of the native map.
pub const UNIT_ID: u8 = 1;

/// Holding register: the valve command, i16 counts over ±10 V.
pub const HR_VALVE_COMMAND: u16 = 0;

/// Input register: measured flow, i16 counts over ±flow full scale.
pub const IR_FLOW: u16 = 0;
/// Input register: status bits.
pub const IR_STATUS: u16 = 1;
/// Input registers: 32-bit sample counter (high word at this address).
pub const IR_SAMPLE: u16 = 2;
/// Input register: the command counts applied over the last rig step.
pub const IR_APPLIED_COMMAND: u16 = 4;
/// Input register: the magic number [`MAGIC`].
pub const IR_MAGIC: u16 = 5;
/// Input register: the map version [`VERSION`].
pub const IR_VERSION: u16 = 6;
/// Input register: the flow full scale, 0.01 L/min.
pub const IR_FLOW_FULL_SCALE: u16 = 7;
/// Input register: the command full scale, 0.01 V.
pub const IR_COMMAND_FULL_SCALE: u16 = 8;
/// Input registers: the rig's sample time, µs (high word at this address).
pub const IR_RIG_TS: u16 = 9;
/// Input registers: the rig's wall-clock step, µs (high word at this address).
pub const IR_TICK: u16 = 11;
/// Number of input registers of the native map.
pub const INPUT_LEN: u16 = 13;

/// Registers 0.. of the process image read every cycle.
pub const PROCESS_IMAGE_LEN: u16 = 5;
/// First register of the device information.
pub const DEVICE_INFO_START: u16 = IR_MAGIC;
/// Registers of the device information.
pub const DEVICE_INFO_LEN: u16 = INPUT_LEN - DEVICE_INFO_START;

/// The magic number in [`IR_MAGIC`]: "EH" in ASCII.
pub const MAGIC: u16 = 0x4548;
/// The version of this map in [`IR_VERSION`].
pub const VERSION: u16 = 2;

/// Status bit: the rig advances.
pub const STATUS_RUNNING: u16 = 1 << 0;
/// Status bit: the flow reading is clipped at full scale.
pub const STATUS_ADC_CLIPPED: u16 = 1 << 1;
/// Status bit: the flow was below the meter's minimum and read as 0.
pub const STATUS_BELOW_MIN_FLOW: u16 = 1 << 2;
/// Status bit: the applied command was clamped by the analog output.
pub const STATUS_DAC_CLAMPED: u16 = 1 << 3;
/// Status bit: the command watchdog expired; the rig holds the safe command.
pub const STATUS_WATCHDOG: u16 = 1 << 4;
/// All defined status bits.
pub const STATUS_DEFINED: u16 = STATUS_RUNNING
    | STATUS_ADC_CLIPPED
    | STATUS_BELOW_MIN_FLOW
    | STATUS_DAC_CLAMPED
    | STATUS_WATCHDOG;

/// Command full scale of the map, V: ±10 V, the NI 9263.
pub const COMMAND_FULL_SCALE_V: f64 = ehvs_core::actuator::NI_9263_FULL_SCALE_V;

/// The native map as a profile file (`profiles/ehvs-native.toml`).
pub const NATIVE_PROFILE_TOML: &str = include_str!("../profiles/ehvs-native.toml");

/// The native map as a [`DeviceProfile`] (TCP to 127.0.0.1:5020, timeout
/// 50 ms; see [`DeviceProfile::with_tcp_address`] and
/// [`DeviceProfile::with_timeout`]).
#[must_use]
pub fn native_profile() -> DeviceProfile {
    // A constant checked by this module's tests.
    DeviceProfile::parse("ehvs-native.toml", NATIVE_PROFILE_TOML)
        .expect("the built-in native profile is valid")
}

/// A register value or device description that is refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapError {
    /// A register holds a value outside its range.
    #[error("register {name} (address {address}) = {value:#06x}: {reason}")]
    OutOfRange {
        /// Register name.
        name: &'static str,
        /// Register address.
        address: u16,
        /// The raw value.
        value: u16,
        /// Why it is refused.
        reason: &'static str,
    },
    /// A profile item holds a raw value that is refused.
    #[error("{item} ({table} register {register}) = {raw}: {reason}")]
    Value {
        /// The profile section (`flow`, `applied_command`, …).
        item: &'static str,
        /// Its table.
        table: crate::profile::Table,
        /// Its first register.
        register: u16,
        /// The raw value (NaN if it did not decode).
        raw: f64,
        /// Why.
        reason: String,
    },
    /// The status register has refused bits set.
    #[error("status (register {register}) = {bits:#06x}: refused bits {refused:#06x} set")]
    Status {
        /// The register.
        register: u16,
        /// Its value.
        bits: u16,
        /// The refused bits among them.
        refused: u16,
    },
    /// A command that cannot be sent.
    #[error(transparent)]
    Command(#[from] crate::profile::CommandError),
    /// A block of the wrong length.
    #[error("{block}: {found} registers, expected {expected}")]
    Length {
        /// Which block.
        block: &'static str,
        /// Registers received.
        found: usize,
        /// Registers expected.
        expected: usize,
    },
    /// A scale that cannot be published exactly.
    #[error("{name} = {value} cannot be published: {reason}")]
    Unpublishable {
        /// The scale's name in the device information block.
        name: &'static str,
        /// The rejected scale.
        value: f64,
        /// What it must be to be published exactly.
        reason: &'static str,
    },
}

/// The signed count of a register word (two's complement).
#[must_use]
pub fn word_to_i16(word: u16) -> i16 {
    i16::from_ne_bytes(word.to_ne_bytes())
}

/// The register word of a signed count (two's complement).
#[must_use]
pub fn i16_to_word(counts: i16) -> u16 {
    u16::from_ne_bytes(counts.to_ne_bytes())
}

/// A 32-bit value as two registers, high word first.
#[must_use]
pub fn u32_to_words(x: u32) -> [u16; 2] {
    [(x >> 16) as u16, (x & 0xFFFF) as u16]
}

/// Two registers, high word first, as a 32-bit value.
#[must_use]
pub fn words_to_u32(hi: u16, lo: u16) -> u32 {
    (u32::from(hi) << 16) | u32::from(lo)
}

/// A scale published in 0.01 units: `round(x · 100)`, required exact to
/// 10⁻⁹ relative and in 1..=65535.
fn centi(name: &'static str, x: f64) -> Result<u16, MapError> {
    let c = (x * 100.0).round();
    if !(x.is_finite() && (1.0..=65535.0).contains(&c)) {
        return Err(MapError::Unpublishable {
            name,
            value: x,
            reason: "must be in 0.01..=655.35",
        });
    }
    if (c - x * 100.0).abs() > 1e-9 * c {
        return Err(MapError::Unpublishable {
            name,
            value: x,
            reason: "must be a whole number of 0.01",
        });
    }
    Ok(c as u16)
}

/// A duration published in whole µs, 1..=2³²−1.
fn micros(name: &'static str, s: f64) -> Result<u32, MapError> {
    let us = (s * 1e6).round();
    if !(s.is_finite() && (1.0..=f64::from(u32::MAX)).contains(&us)) {
        return Err(MapError::Unpublishable {
            name,
            value: s,
            reason: "must be in 1 µs..=4294 s",
        });
    }
    Ok(us as u32)
}

/// The device information block (input registers 5–12 of the native map,
/// or where a profile's `[identity]` puts it), read once per connection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DeviceInfo {
    /// Flow full scale, L/min (a whole number of 0.01 L/min).
    pub flow_full_scale_lpm: f64,
    /// Command full scale, V.
    pub command_full_scale_v: f64,
    /// The rig's sample time, s (whole µs).
    pub rig_ts_s: f64,
    /// The rig's wall-clock step period, s (whole µs).
    pub tick_s: f64,
}

impl DeviceInfo {
    /// The block's words.
    ///
    /// # Errors
    /// [`MapError::Unpublishable`] if a scale is not a whole number of
    /// 0.01 (in 0.01..=655.35) or a time not a whole number of µs.
    pub fn encode(&self) -> Result<[u16; DEVICE_INFO_LEN as usize], MapError> {
        let fs = centi("flow_full_scale_lpm", self.flow_full_scale_lpm)?;
        let cfs = centi("command_full_scale_v", self.command_full_scale_v)?;
        let ts = u32_to_words(micros("rig_ts_s", self.rig_ts_s)?);
        let tick = u32_to_words(micros("tick_s", self.tick_s)?);
        Ok([MAGIC, VERSION, fs, cfs, ts[0], ts[1], tick[0], tick[1]])
    }

    /// Reads the block (addresses in errors are the native map's).
    ///
    /// # Errors
    /// [`MapError::Length`] for a block of the wrong size,
    /// [`MapError::OutOfRange`] for a wrong magic or version, or zero
    /// scales or times.
    pub fn decode(words: &[u16]) -> Result<Self, MapError> {
        if words.len() != usize::from(DEVICE_INFO_LEN) {
            return Err(MapError::Length {
                block: "device information",
                found: words.len(),
                expected: usize::from(DEVICE_INFO_LEN),
            });
        }
        let bad = |name, address, value, reason| MapError::OutOfRange {
            name,
            address,
            value,
            reason,
        };
        if words[0] != MAGIC {
            return Err(bad(
                "magic",
                IR_MAGIC,
                words[0],
                "not an ehvs rig (expected 0x4548)",
            ));
        }
        if words[1] != VERSION {
            return Err(bad(
                "version",
                IR_VERSION,
                words[1],
                "unsupported map version (expected 2)",
            ));
        }
        if words[2] == 0 {
            return Err(bad("flow_full_scale", IR_FLOW_FULL_SCALE, 0, "must be > 0"));
        }
        if words[3] == 0 {
            return Err(bad(
                "command_full_scale",
                IR_COMMAND_FULL_SCALE,
                0,
                "must be > 0",
            ));
        }
        let ts_us = words_to_u32(words[4], words[5]);
        let tick_us = words_to_u32(words[6], words[7]);
        if ts_us == 0 {
            return Err(bad("rig_ts", IR_RIG_TS, 0, "must be > 0"));
        }
        if tick_us == 0 {
            return Err(bad("tick", IR_TICK, 0, "must be > 0"));
        }
        Ok(Self {
            flow_full_scale_lpm: f64::from(words[2]) / 100.0,
            command_full_scale_v: f64::from(words[3]) / 100.0,
            rig_ts_s: f64::from(ts_us) / 1e6,
            tick_s: f64::from(tick_us) / 1e6,
        })
    }
}

/// Status flags of one rig sample ([`IR_STATUS`], bits 0–3; the server
/// adds bit 4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Status {
    /// The rig advances.
    pub running: bool,
    /// The reading is clipped at full scale.
    pub adc_clipped: bool,
    /// The flow was below the meter's minimum and read as 0.
    pub below_min_flow: bool,
    /// The applied command was clamped by the analog output.
    pub dac_clamped: bool,
}

impl Status {
    /// The register word.
    #[must_use]
    pub fn bits(&self) -> u16 {
        u16::from(self.running)
            | (u16::from(self.adc_clipped) << 1)
            | (u16::from(self.below_min_flow) << 2)
            | (u16::from(self.dac_clamped) << 3)
    }
}

/// The 16-bit converter of the native command (±10 V).
#[must_use]
pub fn command_dac() -> Dac16 {
    Dac16::default()
}

#[cfg(test)]
#[allow(clippy::float_cmp)] // the values compared are exact by construction
mod tests {
    use super::*;
    use crate::codec::{RegisterType, WordOrder};
    use crate::profile::Table;

    fn info() -> DeviceInfo {
        DeviceInfo {
            flow_full_scale_lpm: 40.0,
            command_full_scale_v: 10.0,
            rig_ts_s: 0.1,
            tick_s: 0.01,
        }
    }

    #[test]
    fn native_profile_is_the_documented_map() {
        let p = native_profile();
        assert_eq!(p.unit_id, UNIT_ID);
        assert_eq!(p.command.location.register, HR_VALVE_COMMAND);
        assert_eq!(p.command.location.format.ty, RegisterType::I16);
        assert_eq!(p.command.valid_raw, (-32767.0, 32767.0));
        assert!(!p.command.multiple);
        assert_eq!(p.flow.location.table, Table::Input);
        assert_eq!(p.flow.location.register, IR_FLOW);
        let s = p.status.unwrap();
        assert_eq!(s.location.register, IR_STATUS);
        assert_eq!(
            s.refuse_mask,
            !(STATUS_RUNNING | STATUS_BELOW_MIN_FLOW | STATUS_DAC_CLAMPED)
        );
        let c = p.sample_counter.unwrap();
        assert_eq!(
            (c.register, c.format.ty, c.format.order),
            (IR_SAMPLE, RegisterType::U32, WordOrder::HighFirst)
        );
        assert_eq!(p.applied_command.unwrap().register, IR_APPLIED_COMMAND);
        assert_eq!(p.identity, Some(DEVICE_INFO_START));
        assert_eq!(p.watchdog, None);
        // 5 V = 16383.5 counts, rounded half away from zero, as Dac16.
        assert_eq!(p.command.raw_for(5.0).unwrap(), 16384.0);
        assert_eq!(p.command.raw_for(-10.0).unwrap(), -32767.0);
        assert!(p.command.raw_for(f64::NAN).is_err());
        assert!(p.command.raw_for(10.001).is_err());
        assert_eq!(p.command.volts_of(-32768.0), None);
        assert_eq!(p.command.volts_of(32767.0), Some(10.0));
        // 4096 counts · 40/32767 L/min.
        assert_eq!(p.flow.lpm_of(4096.0), Some(4096.0 * (40.0 / 32767.0)));
    }

    #[test]
    fn device_info_round_trip_and_refusals() {
        let words = info().encode().unwrap();
        assert_eq!(words, [MAGIC, VERSION, 4000, 1000, 1, 34464, 0, 10000]);
        assert_eq!(DeviceInfo::decode(&words).unwrap(), info());
        let mut bad = words;
        bad[0] = 0x1234;
        assert!(DeviceInfo::decode(&bad).is_err());
        let mut bad = words;
        bad[1] = 1;
        assert!(DeviceInfo::decode(&bad).is_err());
        assert!(DeviceInfo::decode(&words[..7]).is_err());
        let odd = DeviceInfo {
            flow_full_scale_lpm: 33.333,
            ..info()
        };
        assert!(odd.encode().is_err());
    }

    #[test]
    fn status_bits() {
        let s = Status {
            running: true,
            dac_clamped: true,
            ..Status::default()
        };
        assert_eq!(s.bits(), STATUS_RUNNING | STATUS_DAC_CLAMPED);
    }
}
