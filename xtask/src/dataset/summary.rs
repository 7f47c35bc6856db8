//! The run's summaries, rebuilt from every record: `summary.csv` (every
//! column), `summary.md` and `report.html` (the brief columns; the page
//! sortable, with each mesh's picture, from the template `report.html`
//! beside this file).

use super::record::Record;
use std::fmt::Write as _;

/// The page's template: `{{counts}}`, `{{header}}` and `{{rows}}` are
/// filled in.
const REPORT_TEMPLATE: &str = include_str!("report.html");

/// How a column's cell is read from a record.
enum Cell {
    /// Computed from the record.
    Fn(fn(&Record) -> Option<String>),
    /// An integer at a JSON pointer.
    Int(&'static str),
    /// A number at a pointer, to so many decimals.
    Num(&'static str, usize),
    /// A fraction at a pointer, as a percentage to one decimal.
    Pct(&'static str),
    /// A boolean at a pointer, as yes or no.
    YesNo(&'static str),
}

/// One column of the summaries.
struct Column {
    name: &'static str,
    /// Shown in summary.md and report.html (the CSV has every column).
    brief: bool,
    cell: Cell,
}

impl Column {
    /// The cell of a record, `None` for an empty one.
    fn cell(&self, r: &Record) -> Option<String> {
        match self.cell {
            Cell::Fn(f) => f(r),
            Cell::Int(p) => r.i64_at(p).map(|x| x.to_string()),
            Cell::Num(p, d) => r.f64_at(p).map(|x| format!("{x:.d$}")),
            Cell::Pct(p) => r.f64_at(p).map(|x| format!("{:.1}", 100.0 * x)),
            Cell::YesNo(p) => r.bool_at(p).map(|b| if b { "yes" } else { "no" }.into()),
        }
    }
}

const fn col(name: &'static str, brief: bool, cell: Cell) -> Column {
    Column { name, brief, cell }
}

use Cell::{Int, Num, Pct, YesNo};

const COLUMNS: &[Column] = &[
    col("mesh", true, Cell::Fn(|r| Some(r.mesh.clone()))),
    col("status", true, Cell::Fn(|r| Some(r.status.clone()))),
    col("error", false, Cell::Fn(|r| r.error.clone())),
    col("vertices", true, Int("/report/n_vertices")),
    col("triangles", false, Int("/eval/mesh/triangles")),
    col("constraints", true, Int("/report/fit/n_constraints")),
    col("solver", true, Cell::Fn(|r| r.str_at("/report/fit/solver").map(String::from))),
    col("rbf_radius", true, Num("/report/fit/rbf_radius", 4)),
    col("t_prepare_s", false, Num("/report/timings/prepare", 3)),
    col("t_fit_s", true, Num("/report/timings/fit", 3)),
    col("t_shrinking_s", true, Num("/report/timings/shrinking", 3)),
    col("t_skeleton_s", true, Num("/report/timings/skeleton", 3)),
    col("t_total_s", true, Num("/report/timings/total", 3)),
    col("wall_s", false, Cell::Fn(|r| Some(format!("{:.3}", r.wall_seconds)))),
    col("peak_rss_mib", true, Cell::Fn(|r| r.peak_rss_kib.map(|k| format!("{:.1}", k as f64 / 1024.0)))),
    col("nodes", false, Int("/eval/topology/skeleton/nodes")),
    col("edges", false, Int("/eval/topology/skeleton/edges")),
    col("components", true, Int("/eval/topology/skeleton/components")),
    col("leaves", false, Int("/eval/topology/skeleton/leaves")),
    col("junctions", false, Int("/eval/topology/skeleton/junctions")),
    col("pieces_joined", false, Int("/report/n_pieces_joined")),
    col("pieces_bridged", false, Int("/report/n_pieces_bridged")),
    col("leaves_traced", false, Int("/report/n_leaves_traced")),
    col("clusters_onto_axis", false, Int("/report/n_clusters_onto_axis")),
    col("clusters_centred_flat", false, Int("/report/n_clusters_centred_flat")),
    col("mesh_components", true, Int("/eval/topology/mesh_components")),
    col("mesh_bodies", true, Int("/eval/topology/mesh_bodies")),
    col("loops", true, Int("/eval/topology/skeleton/loops")),
    col("mesh_genus", true, Int("/eval/topology/mesh_genus")),
    col("solid_genus", false, Int("/eval/topology/solid_genus")),
    col("mesh_closed", false, YesNo("/eval/topology/mesh_closed")),
    col("components_match", false, YesNo("/eval/topology/components_match")),
    col("loops_match", false, YesNo("/eval/topology/loops_match")),
    col("deviation", true, Num("/eval/appendix_b/deviation", 4)),
    col("rms_e", false, Num("/eval/appendix_b/rms_e", 4)),
    col("mean_rho_rel", false, Cell::Fn(|r| r.mean_rho_rel().map(|x| format!("{x:.4}")))),
    col("inside_pct", true, Pct("/eval/inside/fraction")),
    col("truth_mean_dist_r", true, Num("/eval/truth/mean_dist_r", 4)),
    col("truth_max_dist_r", false, Num("/eval/truth/max_dist_r", 4)),
    col("truth_coverage_pct", true, Pct("/eval/truth/coverage")),
    col("truth_components_match", false, YesNo("/eval/truth/components_match")),
    col("truth_loops_match", false, YesNo("/eval/truth/loops_match")),
    col("warnings", false, Cell::Fn(|r| r.ok().then(|| r.warnings.join("; ")))),
];

fn brief_columns() -> impl Iterator<Item = &'static Column> {
    COLUMNS.iter().filter(|c| c.brief)
}

/// "N meshes: N ok, N failed."
fn counts(records: &[Record]) -> String {
    let n_ok = records.iter().filter(|r| r.ok()).count();
    format!("{} meshes: {} ok, {} failed.", records.len(), n_ok, records.len() - n_ok)
}

/// `summary.csv`: one row per record, every column.
pub fn summary_csv(records: &[Record]) -> anyhow::Result<String> {
    let mut w = csv::Writer::from_writer(Vec::new());
    w.write_record(COLUMNS.iter().map(|c| c.name))?;
    for r in records {
        w.write_record(COLUMNS.iter().map(|c| c.cell(r).unwrap_or_default()))?;
    }
    Ok(String::from_utf8(w.into_inner()?)?)
}

fn md_cell(s: &str) -> String {
    s.replace('|', "\\|").replace('\n', " ")
}

/// `summary.md`: the brief columns as a table, then the failures with
/// their errors.
pub fn summary_md(records: &[Record]) -> String {
    let mut s = format!("# Dataset run\n\n{}\n\n", counts(records));
    let _ = writeln!(s, "| {} |", brief_columns().map(|c| c.name).collect::<Vec<_>>().join(" | "));
    let _ = writeln!(s, "|{}", brief_columns().map(|_| "---|").collect::<String>());
    for r in records {
        let cells: Vec<String> = brief_columns().map(|c| md_cell(&c.cell(r).unwrap_or_else(|| "-".into()))).collect();
        let _ = writeln!(s, "| {} |", cells.join(" | "));
    }
    let failures: Vec<&Record> = records.iter().filter(|r| !r.ok()).collect();
    if !failures.is_empty() {
        s.push_str("\n## Failures\n\n");
        for r in failures {
            let _ = writeln!(s, "- `{}`: {}", r.mesh, md_cell(r.error.as_deref().unwrap_or("unknown error")));
        }
    }
    s.push_str(
        "\nTimes in seconds (the pipeline's stages); peak memory is the child process's VmHWM; deviation is \
         Appendix B's sqrt(mean((e-1)^2)); inside is the percentage of skeleton points inside the mesh; truth \
         columns compare with `<name>.truth.json` when present (distance over local radius, coverage within \
         half a radius).\n",
    );
    s
}

/// Escapes text for HTML, in an element or a double-quoted attribute.
pub fn esc(s: &str) -> std::borrow::Cow<'_, str> {
    html_escape::encode_double_quoted_attribute(s)
}

/// Escapes a file name for a relative URL: the stem can hold spaces or `#`.
fn url_escape(s: &str) -> String {
    let mut o = String::new();
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-_.~".contains(&b) {
            o.push(b as char);
        } else {
            let _ = write!(o, "%{b:02X}");
        }
    }
    o
}

/// `report.html`: the brief columns, sortable by clicking a header, each
/// mesh's picture beside its row (relative links to the PNGs next to the
/// page), no external resources.
pub fn report_html(records: &[Record]) -> String {
    let header: String = brief_columns().map(|c| format!("<th>{}</th>", esc(c.name))).collect();
    let mut rows = String::new();
    for r in records {
        let _ = write!(rows, "<tr{}>", if r.ok() { "" } else { " class=\"failed\"" });
        if r.ok() {
            let u = url_escape(&format!("{}.png", r.stem));
            let _ =
                write!(rows, "<td data-v=\"\"><a href=\"{u}\"><img src=\"{u}\" loading=\"lazy\" alt=\"\"></a></td>");
        } else {
            rows.push_str("<td data-v=\"\"></td>");
        }
        for c in brief_columns() {
            let v = c.cell(r).unwrap_or_default();
            let e = esc(&v);
            let _ = write!(rows, "<td data-v=\"{e}\">{}</td>", if v.is_empty() { "-" } else { &e });
        }
        let err = esc(r.error.as_deref().unwrap_or(""));
        let _ = writeln!(rows, "<td data-v=\"{err}\">{err}</td></tr>");
    }
    REPORT_TEMPLATE.replace("{{counts}}", &counts(records)).replace("{{header}}", &header).replace("{{rows}}", &rows)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::record::tests::record;

    #[test]
    fn summaries_hold_every_record() {
        let recs = [record("a.off", true), record("b.off", false)];
        let csv = summary_csv(&recs).unwrap();
        let lines: Vec<&str> = csv.lines().collect();
        assert_eq!(lines.len(), 3);
        assert!(lines[1].starts_with("a.off,ok,,10,16,,pou,,,,,,2.000,1.500,"), "{}", lines[1]);
        assert!(lines[2].starts_with("b.off,failed,\"bad, \"\"broken\"\" <file>\","));
        let md = summary_md(&recs);
        assert!(md.contains("| a.off | ok | 10 |") && md.contains("## Failures"));
        assert!(md.contains("2 meshes: 1 ok, 1 failed."));
        let html = report_html(&recs);
        assert!(html.contains("<img src=\"a.png\"") && !html.contains("b.png"));
        assert!(html.contains("&lt;file&gt;") && html.contains("<script>"));
        assert!(html.contains("<td data-v=\"0.2500\">0.2500</td>"), "deviation cell");
        assert!(!html.contains("{{"), "every placeholder filled");
        assert!(!html.contains("http"), "self-contained");
        let back: Record = serde_json::from_str(&serde_json::to_string(&recs[0]).unwrap()).unwrap();
        assert_eq!(back, recs[0]);
    }

    #[test]
    fn csv_quotes_a_mesh_name_with_a_comma_and_a_quote() {
        let mut r = record("a.off", true);
        r.mesh = "odd, \"named\".off".into();
        let csv = summary_csv(std::slice::from_ref(&r)).unwrap();
        assert!(csv.lines().nth(1).unwrap().starts_with("\"odd, \"\"named\"\".off\",ok,"), "{csv}");
        // It reads back as the same fields, every row as long as the header.
        let mut rd = csv::Reader::from_reader(csv.as_bytes());
        let header = rd.headers().unwrap().clone();
        let rows: Vec<csv::StringRecord> = rd.records().map(Result::unwrap).collect();
        assert_eq!(rows.len(), 1);
        assert_eq!(rows[0].len(), header.len());
        assert_eq!(&rows[0][0], "odd, \"named\".off");
        assert_eq!(&rows[0][1], "ok");
    }

    #[test]
    fn html_escapes_a_script_in_a_mesh_name() {
        let mut r = record("a.off", true);
        r.mesh = "<script>alert(\"x\")</script>.off".into();
        let html = report_html(&[r]);
        assert!(html.contains("&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;.off"));
        assert_eq!(html.matches("<script>").count(), 1, "only the page's own script");
        assert_eq!(esc("a & b"), "a &amp; b");
    }
}
