//! The functions `xynr bench` times, as a closed set: each timing loop matches on it without a
//! catch-all arm, so a function added here must be given a loop everywhere it is timed.

use std::fmt;
use std::str::FromStr;

/// One function of the flat maps and the controller.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Function {
    /// The flat map: σ and the CP_n jets to the state and the feedforward.
    FlatMap,
    /// Its inverse: the extended state to the CP_n jets.
    StateToFlat,
    /// The drift f(x) of the extended state.
    F,
    /// The input field g(x)·u.
    G,
    /// The dynamic-feedback controller.
    Controller,
    /// One fused closed-loop step (the state to the control, given the reference and the gains).
    TrackStep,
}

impl Function {
    /// Every function, in the order `xynr bench` prints them.
    pub const ALL: [Function; 6] = [
        Function::FlatMap,
        Function::StateToFlat,
        Function::F,
        Function::G,
        Function::Controller,
        Function::TrackStep,
    ];

    /// The name `xynr bench` prints (`bench flat_map n=...`) and the emitted functions carry.
    pub fn name(self) -> &'static str {
        match self {
            Function::FlatMap => "flat_map",
            Function::StateToFlat => "state_to_flat",
            Function::F => "f",
            Function::G => "g",
            Function::Controller => "controller",
            Function::TrackStep => "track_step",
        }
    }
}

impl FromStr for Function {
    type Err = String;

    /// A printed name back; an unknown one is refused with the list, never taken for another.
    fn from_str(s: &str) -> Result<Self, String> {
        Function::ALL.into_iter().find(|f| f.name() == s).ok_or_else(|| {
            let names: Vec<&str> = Function::ALL.iter().map(|f| f.name()).collect();
            format!("no bench function {s:?}: one of {}", names.join(", "))
        })
    }
}

impl fmt::Display for Function {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::Function;

    /// The printed names are the ones the bench lines have always carried, each once, and parse
    /// back; a misspelt one is refused.
    #[test]
    fn names_are_todays_and_distinct() {
        let names: Vec<String> = Function::ALL.iter().map(|f| f.to_string()).collect();
        assert_eq!(
            names,
            ["flat_map", "state_to_flat", "f", "g", "controller", "track_step"]
        );
        for f in Function::ALL {
            assert_eq!(f.name().parse::<Function>(), Ok(f));
        }
        let e = "track_stp".parse::<Function>().unwrap_err();
        assert!(e.contains("track_stp") && e.contains("track_step"), "{e}");
    }
}
