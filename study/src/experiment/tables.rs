//! The paper-style tables, built once as rows of strings and rendered as aligned text (the
//! terminal) or HTML (`index.html`).

use super::frames::{EvaluateSummary, IkSummary, ScoreRow};

/// A table: a caption, headers and rows of already formatted cells.
#[derive(Debug, Clone, PartialEq)]
pub struct TextTable {
    /// Caption shown above the table.
    pub caption: String,
    /// Column headers.
    pub headers: Vec<String>,
    /// Rows of cells (same length as `headers`).
    pub rows: Vec<Vec<String>>,
}

fn f4(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.4}")
    } else {
        "—".into()
    }
}

fn e3(x: f64) -> String {
    if x.is_finite() {
        format!("{x:.3e}")
    } else {
        "—".into()
    }
}

fn score_rows(rows: &[ScoreRow], with_trial: bool) -> Vec<Vec<String>> {
    rows.iter()
        .map(|r| {
            let mut v = Vec::new();
            if with_trial {
                v.push(r.trial.clone().unwrap_or_default());
            }
            v.extend([
                r.motion.clone(),
                r.model.clone(),
                r.phi_ed.n.to_string(),
                f4(r.phi_ed.r2),
                f4(r.phi_pr.r2),
                f4(r.phi_ed.rmse_rad),
                f4(r.phi_pr.rmse_rad),
                f4(r.phi_ed.max_abs_rad),
                f4(r.phi_pr.max_abs_rad),
            ]);
            v
        })
        .collect()
}

fn score_headers(with_trial: bool) -> Vec<String> {
    let mut h: Vec<String> = Vec::new();
    if with_trial {
        h.push("trial".into());
    }
    h.extend(
        [
            "motion",
            "model",
            "n",
            "R² θ1",
            "R² θ2",
            "RMSE θ1 (rad)",
            "RMSE θ2 (rad)",
            "max|e| θ1 (rad)",
            "max|e| θ2 (rad)",
        ]
        .map(String::from),
    );
    h
}

/// Fig. 9 / Fig. 10 as tables: per motion (trials pooled) and per trial.
pub fn evaluate_tables(s: &EvaluateSummary) -> Vec<TextTable> {
    let filt = match s.filter_hz {
        Some(hz) => format!("predictions zero-phase low-passed at {hz} Hz"),
        None => "predictions unfiltered".into(),
    };
    vec![
        TextTable {
            caption: format!("Girdle prediction per motion (θ1 = φed, θ2 = φpr; {filt})"),
            headers: score_headers(false),
            rows: score_rows(&s.motions, false),
        },
        TextTable {
            caption: "Girdle prediction per trial".into(),
            headers: score_headers(true),
            rows: score_rows(&s.trials, true),
        },
    ]
}

/// Table 2 (IK performance per motion and solver).
pub fn ik_table(s: &IkSummary) -> TextTable {
    TextTable {
        caption: format!("IK per motion and solver (Table 2; {})", s.stepping),
        headers: [
            "motion",
            "solver",
            "frames",
            "max Eθ1 (rad)",
            "max Eθ2 (rad)",
            "max Eω (rad)",
            "median |Δp| (m)",
            "max |Δp| (m)",
            "max |θb−θ| 3–7 (rad)",
            "iter median",
            "iter p99",
            "converged",
        ]
        .map(String::from)
        .to_vec(),
        rows: s
            .rows
            .iter()
            .map(|r| {
                vec![
                    r.motion.clone(),
                    r.solver.clone(),
                    r.n_frames.to_string(),
                    e3(r.max_e_theta1_rad),
                    e3(r.max_e_theta2_rad),
                    e3(r.max_e_omega_rad),
                    e3(r.median_e_pos_m),
                    e3(r.max_e_pos_m),
                    e3(r.max_e_arm_baseline_rad),
                    format!("{:.1}", r.iterations_median),
                    format!("{:.1}", r.iterations_p99),
                    format!("{:.1} %", 100.0 * r.converged_fraction),
                ]
            })
            .collect(),
    }
}

/// The paper's published numbers (§4.3, Table 2), for side-by-side reading.
pub fn paper_table() -> TextTable {
    let row = |a: &str, b: &str| vec![a.to_string(), b.to_string()];
    TextTable {
        caption: "The paper's numbers (§4.3, Fig. 9–11, Table 2)".into(),
        headers: vec!["quantity".into(), "paper".into()],
        rows: vec![
            row(
                "R² θ1 (clean table, reach to mouth, arm cycling)",
                "> 0.8 each",
            ),
            row(
                "R² θ2 clean table / reach to mouth / arm cycling",
                "0.952 / 0.592 / 0.621",
            ),
            row(
                "touch head RMSE θ1 MLS-SVR vs polynomial",
                "0.0201 vs 0.0242 rad",
            ),
            row(
                "touch head max|e| θ1 MLS-SVR vs polynomial",
                "0.0275 vs 0.0543 rad",
            ),
            row(
                "touch head RMSE θ2 MLS-SVR vs polynomial",
                "0.0125 vs 0.0237 rad",
            ),
            row(
                "touch head max|e| θ2 MLS-SVR vs polynomial",
                "0.0218 vs 0.0565 rad",
            ),
            row(
                "CTPPG-IK max Eθ1 / Eθ2 (arm cycling)",
                "2.07e-3 / 3.04e-3 rad",
            ),
            row("J-IK max Eθ1 / Eθ2", "0.298 / 0.179 rad"),
        ],
    }
}

impl TextTable {
    /// Aligned plain text with the caption on top.
    pub fn to_text(&self) -> String {
        let n = self.headers.len();
        let width = |i: usize| {
            self.rows
                .iter()
                .map(|r| r.get(i).map_or(0, |c| c.chars().count()))
                .chain([self.headers[i].chars().count()])
                .max()
                .unwrap_or(0)
        };
        let w: Vec<usize> = (0..n).map(width).collect();
        let line = |cells: &[String]| {
            cells
                .iter()
                .enumerate()
                .map(|(i, c)| format!("{c:<width$}", width = w[i]))
                .collect::<Vec<_>>()
                .join("  ")
                .trim_end()
                .to_string()
        };
        let mut out = format!("{}\n{}\n", self.caption, line(&self.headers));
        out.push_str(&format!(
            "{}\n",
            "-".repeat(w.iter().sum::<usize>() + 2 * n.saturating_sub(1))
        ));
        for r in &self.rows {
            out.push_str(&line(r));
            out.push('\n');
        }
        out
    }

    /// A Markdown (GitHub) table with the caption as a bold line above it; `|` in cells is
    /// escaped. `docs/experiment.md` pastes these rows, and the docs check regenerates them.
    pub fn to_markdown(&self) -> String {
        let line = |cells: &[String]| {
            let cells: Vec<String> = cells.iter().map(|c| c.replace('|', "\\|")).collect();
            format!("| {} |\n", cells.join(" | "))
        };
        let mut out = format!("**{}**\n\n", self.caption);
        out.push_str(&line(&self.headers));
        out.push_str(&format!("|{}\n", "---|".repeat(self.headers.len())));
        for r in &self.rows {
            out.push_str(&line(r));
        }
        out
    }

    /// An HTML `<table>` with a caption (cells escaped).
    pub fn to_html(&self) -> String {
        let mut s = format!(
            "<table>\n<caption>{}</caption>\n<tr>",
            html_escape(&self.caption)
        );
        for h in &self.headers {
            s.push_str(&format!("<th>{}</th>", html_escape(h)));
        }
        s.push_str("</tr>\n");
        for r in &self.rows {
            s.push_str("<tr>");
            for c in r {
                s.push_str(&format!("<td>{}</td>", html_escape(c)));
            }
            s.push_str("</tr>\n");
        }
        s.push_str("</table>\n");
        s
    }
}

/// Several tables as one Markdown document (blank line between tables).
pub fn markdown(tables: &[TextTable]) -> String {
    tables
        .iter()
        .map(TextTable::to_markdown)
        .collect::<Vec<_>>()
        .join("\n")
}

/// Escapes `&`, `<`, `>` and `"` for HTML text and attributes.
pub fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}
