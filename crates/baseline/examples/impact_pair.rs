//! The yardstick as a whole process, to time against `clunk simulate` from outside:
//! `impact_pair MODEL DT STEPS` integrates the impact pair of the model file (laid out as
//! `fixtures/ip_b1mm.json`) from rest and prints its final state and the switches located.

use baseline::ImpactPair;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let [_, model, dt, steps] = args.as_slice() else {
        eprintln!("usage: impact_pair MODEL DT STEPS");
        std::process::exit(2);
    };
    let text = std::fs::read_to_string(model).unwrap_or_else(|e| {
        eprintln!("{model}: {e}");
        std::process::exit(1);
    });
    let json: serde_json::Value = serde_json::from_str(&text).unwrap_or_else(|e| {
        eprintln!("{model}: {e}");
        std::process::exit(1);
    });
    let (Ok(dt), Ok(steps)) = (dt.parse::<f64>(), steps.parse::<u64>()) else {
        eprintln!("DT is a number of seconds, STEPS a count");
        std::process::exit(2);
    };
    let pair = ImpactPair::from_model(&json);
    let (end, switches) = pair.run_from_rest(dt, steps);
    println!(
        "t = {} s, u = {:?}, v = {:?}, {switches} switches",
        end.t, end.u, end.v
    );
}
