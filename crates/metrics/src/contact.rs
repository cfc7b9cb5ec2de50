//! Contact events read off a sampled contact-state series (-1, 0, +1).

/// One change of contact state between two samples, dated at the later one.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    /// Time of the first sample in the new state (s).
    pub t: f64,
    /// State before.
    pub from: i8,
    /// State after.
    pub to: i8,
}

/// What a contact-state series says.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactEvents {
    /// Every change, in time order.
    pub transitions: Vec<Transition>,
    /// Entries into contact: changes to +1 or -1 (from 0, or straight from the other flank).
    pub impacts: usize,
    /// Time of the first sample in contact, if any.
    pub first_contact: Option<f64>,
    /// Time spent in states -1, 0 and +1 (s), each sample's state held until the next sample.
    pub time_in_state: [f64; 3],
}

impl ContactEvents {
    /// Reads a series of states `s_k` at times `t_k`.
    ///
    /// # Panics
    /// If the series differ in length or a state is not -1, 0 or +1.
    #[track_caller]
    #[must_use]
    pub fn from_series(t: &[f64], state: &[i8]) -> Self {
        assert_eq!(t.len(), state.len(), "times and states differ in length");
        assert!(
            state.iter().all(|s| (-1..=1).contains(s)),
            "states must be -1, 0 or +1"
        );
        let mut transitions = Vec::new();
        let mut time_in_state = [0.0; 3];
        for k in 1..t.len() {
            time_in_state[(state[k - 1] + 1) as usize] += t[k] - t[k - 1];
            if state[k] != state[k - 1] {
                transitions.push(Transition {
                    t: t[k],
                    from: state[k - 1],
                    to: state[k],
                });
            }
        }
        Self {
            impacts: transitions.iter().filter(|tr| tr.to != 0).count(),
            first_contact: t.iter().zip(state).find(|(_, s)| **s != 0).map(|(t, _)| *t),
            transitions,
            time_in_state,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn by_hand() {
        let t = [0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0];
        let s = [0, 0, 1, 1, 0, -1, 1];
        let e = ContactEvents::from_series(&t, &s);
        assert_eq!(e.transitions.len(), 4);
        assert_eq!(
            e.transitions[0],
            Transition {
                t: 2.0,
                from: 0,
                to: 1
            }
        );
        assert_eq!(
            e.transitions[3],
            Transition {
                t: 6.0,
                from: -1,
                to: 1
            }
        );
        // 0 -> 1, 0 -> -1, -1 -> 1 enter a flank; 1 -> 0 does not.
        assert_eq!(e.impacts, 3);
        assert_eq!(e.first_contact, Some(2.0));
        // Held states: 0 on [0,2) and [4,5): 3 s; +1 on [2,4): 2 s; -1 on [5,6): 1 s.
        assert_eq!(e.time_in_state, [1.0, 3.0, 2.0]);
    }

    #[test]
    fn never_in_contact() {
        let e = ContactEvents::from_series(&[0.0, 1.0], &[0, 0]);
        assert_eq!((e.impacts, e.first_contact), (0, None));
    }
}
