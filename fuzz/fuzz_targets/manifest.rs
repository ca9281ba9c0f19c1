//! Fuzzes manifest and run-state parsing: arbitrary bytes must parse or be
//! refused, and whatever parses must round-trip through JSON unchanged.
#![no_main]

use libfuzzer_sys::fuzz_target;
use sdsweep::run::RunState;
use sdsweep::output::manifest::Manifest;

fuzz_target!(|data: &[u8]| {
    if let Ok(m) = serde_json::from_slice::<Manifest>(data) {
        let text = serde_json::to_string(&m).expect("a parsed manifest serialises");
        let back: Manifest = serde_json::from_str(&text).expect("and parses again");
        // NaN never equals itself; compare the serialised forms instead.
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
    }
    if let Ok(s) = serde_json::from_slice::<RunState>(data) {
        let text = serde_json::to_string(&s).expect("a parsed run state serialises");
        let back: RunState = serde_json::from_str(&text).expect("and parses again");
        assert_eq!(serde_json::to_string(&back).unwrap(), text);
    }
});
