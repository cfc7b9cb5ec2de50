//! The impact report as a readable table (`clunk simulate --report`).

use std::fmt::Write;

use drivetrain::MeshSummary;

fn opt(x: Option<f64>, f: impl Fn(f64) -> String) -> String {
    x.map_or_else(|| "-".to_owned(), f)
}

/// Per mesh: the totals, then one line per contact episode.
pub fn table(meshes: &[MeshSummary]) -> String {
    let mut s = String::new();
    for m in meshes {
        let st = m.time_in_state;
        let _ = writeln!(
            s,
            "mesh {}: {} impacts ({} on the drive flank, {} on the back flank), {} separations, \
             first contact {}, hardest impact {:.4e} m/s{}, impact energy {:.4e} J (m_eff {:.4e} \
             kg), max force {:.4e} N\n  time on the drive flank {:.4} s, free {:.4} s, on the back \
             flank {:.4} s",
            m.name,
            m.impacts,
            m.drive_impacts,
            m.back_impacts,
            m.separations,
            opt(m.first_contact_time, |t| format!("at {t:.6} s")),
            m.max_impact_velocity,
            opt(m.max_impact_time, |t| format!(" at {t:.6} s")),
            m.impact_energy,
            m.effective_mass,
            m.max_force,
            st.drive_flank,
            st.free,
            st.back_flank
        );
        if m.episodes.is_empty() {
            continue;
        }
        let _ = writeln!(
            s,
            "  {:>3} {:>5} {:>12} {:>12} {:>11} {:>13} {:>13} {:>12} {:>12}",
            "#",
            "flank",
            "start (s)",
            "end (s)",
            "length (s)",
            "impact (m/s)",
            "rebound (m/s)",
            "peak |F| (N)",
            "impulse (N s)"
        );
        for (i, e) in m.episodes.iter().enumerate() {
            let _ = writeln!(
                s,
                "  {:>3} {:>5} {:>12.6} {:>12} {:>11.6} {:>13} {:>13} {:>12.4e} {:>12.4e}",
                i + 1,
                if e.flank == nonlin::Contact::Positive {
                    "+1"
                } else {
                    "-1"
                },
                e.start,
                opt(e.end, |t| format!("{t:.6}")),
                e.duration,
                if e.impact {
                    format!("{:.4e}", e.impact_velocity)
                } else {
                    "(start)".into()
                },
                opt(e.rebound_velocity, |v| format!("{v:.4e}")),
                e.peak_force,
                e.impulse
            );
        }
    }
    s
}
