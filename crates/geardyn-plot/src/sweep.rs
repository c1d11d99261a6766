//! The figures of a finished sweep folder, drawn from its `sweep.json`, `points.csv` and
//! `poincare.csv`.

use crate::figure::{Figure, Heatmap, Legend, Series, Style};
use geardyn_core::sweep::{read_table, Axis, Manifest, Table};
use std::collections::HashMap;
use std::path::Path;

fn direction_color(d: &str) -> usize {
    match d {
        "down" => 1,
        "up" => 0,
        _ => 2,
    }
}

/// Axis label of a swept case key: the quantity and its unit, from the case schema (e.g.
/// `load.input_speed_rpm` → "input speed ω1 [rpm]", `pinion.eccentricity` → "pinion mass
/// eccentricity ρ [m]"); the key itself if the schema does not know it.
pub(crate) fn label_of(key: &str) -> String {
    let Some((path, name)) = key.rsplit_once('.') else {
        return key.to_string();
    };
    let section = path.split('.').next_back().unwrap_or(path);
    let Some(spec) = geardyn_core::case::schema::key_def(path, name) else {
        return key.to_string();
    };
    let what = spec.what.strip_prefix("the ").unwrap_or(spec.what);
    let what = what.replace(" (energy model)", "");
    match section {
        "pinion" | "gear" if !what.starts_with(section) => format!("{section} {what}"),
        _ => what,
    }
}

/// Whether a swept key is a speed, so that a response against it is a frequency response.
fn is_speed(key: &str) -> bool {
    key.ends_with("_rpm")
}

/// Smallest y span of a sweep plot in µm: 10 × `simulation.atol` of the swept case (the
/// integration noise of a constant is 10–16 atol), so that noise does not pass for a jump.
fn noise_span_um(case_toml: &str) -> f64 {
    let atol = toml::from_str::<toml::Table>(case_toml)
        .ok()
        .and_then(|t| t.get("simulation")?.get("atol")?.as_float())
        .unwrap_or(1e-12);
    10.0 * atol * 1e6
}

/// Draws the plots of a finished sweep folder from its `sweep.json`, `points.csv` and
/// `poincare.csv`: `bifurcation` and `frequency_response` for one-parameter sweeps,
/// `regime_map_<direction>` and `p2p_map_<direction>` for grids.
pub fn plots(dir: &Path) -> Result<(), String> {
    let text = std::fs::read_to_string(dir.join("sweep.json")).map_err(|e| e.to_string())?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    let pts = read_table(&dir.join("points.csv")).map_err(|e| e.to_string())?;
    let dirs = pts.texts("direction");
    let mut names: Vec<String> = Vec::new();
    for d in &dirs {
        if !names.contains(d) {
            names.push(d.clone());
        }
    }
    let s = Swept {
        dir,
        m: &m,
        pts: &pts,
        dirs: &dirs,
        names: &names,
    };
    match &m.spec.axis2 {
        Some(a2) => s.maps(a2),
        None => {
            let figure = |title: String, y: &str| {
                Figure::new(title, label_of(&m.spec.axis.key), y)
                    .with_log_x(m.spec.axis.log)
                    .with_min_y_span(noise_span_um(&m.case))
                    .with_legend(Legend::Auto)
            };
            s.responses(&figure)?;
            s.bifurcation(&figure)
        }
    }
}

const UM: f64 = 1e6;

/// A finished sweep folder being drawn: its manifest, points and the directions in them.
struct Swept<'a> {
    dir: &'a Path,
    m: &'a Manifest,
    pts: &'a Table,
    /// Direction of each point, and the distinct directions in order.
    dirs: &'a [String],
    names: &'a [String],
}

impl Swept<'_> {
    /// A two-parameter grid: `regime_map_<direction>` and `p2p_map_<direction>`.
    fn maps(&self, a2: &Axis) -> Result<(), String> {
        let (key, key2) = (&self.m.spec.axis.key, &a2.key);
        let (x, y) = (self.pts.numbers(key), self.pts.numbers(key2));
        let p2p = self.pts.numbers("dte_p2p");
        let regime = self.pts.texts("regime");
        let status = self.pts.texts("status");
        let cats = geardyn_core::analysis::ImpactRegime::ALL.map(|r| r.name());
        // Plot axes must increase.
        let mut sx = self.m.spec.axis.values();
        sx.sort_by(f64::total_cmp);
        let mut sy = a2.values();
        sy.sort_by(f64::total_cmp);
        let find = |v: &[f64], a: f64| v.iter().position(|&b| b == a);
        let logs = (self.m.spec.axis.log, a2.log);
        for name in self.names {
            let mut rv = vec![f64::NAN; sx.len() * sy.len()];
            let mut pv = vec![f64::NAN; sx.len() * sy.len()];
            for k in (0..self.pts.rows.len()).filter(|&k| &self.dirs[k] == name) {
                if let (Some(i), Some(j)) = (find(&sx, x[k]), find(&sy, y[k])) {
                    let c = j * sx.len() + i;
                    if status[k] == "ok" {
                        rv[c] = (cats.iter().position(|s| *s == regime[k]))
                            .map_or(f64::NAN, |p| p as f64);
                        pv[c] = p2p[k] * UM;
                    }
                }
            }
            let map = |title: String, v: Vec<f64>| {
                Heatmap::new(
                    title,
                    label_of(key),
                    label_of(key2),
                    sx.clone(),
                    sy.clone(),
                    v,
                )
                .with_log_axes(logs.0, logs.1)
            };
            map(format!("impact regime ({name})"), rv)
                .with_categories(cats)
                .save(&self.dir.join(format!("regime_map_{name}")))
                .map_err(|e| e.to_string())?;
            map(format!("DTE peak-to-peak ({name})"), pv)
                .with_colorbar_label("DTE p2p [µm]")
                .save(&self.dir.join(format!("p2p_map_{name}")))
                .map_err(|e| e.to_string())?;
        }
        Ok(())
    }

    /// One parameter: `frequency_response` (DTE p2p) and `frequency_response_rms` (its std),
    /// one line per direction.
    fn responses(&self, figure: &dyn Fn(String, &str) -> Figure) -> Result<(), String> {
        let key = &self.m.spec.axis.key;
        let x = self.pts.numbers(key);
        let p2p = self.pts.numbers("dte_p2p");
        let rms = self.pts.numbers("dte_std");
        let title = |what: &str| {
            if is_speed(key) {
                format!("frequency response: {what}")
            } else {
                format!("{what} vs {key}")
            }
        };
        let mut fr = figure(title("DTE peak-to-peak"), "DTE peak-to-peak [µm]");
        let mut fr_rms = figure(
            title("DTE standard deviation"),
            "DTE standard deviation [µm]",
        );
        for name in self.names {
            let mut xs: Vec<(f64, f64, f64)> = (0..x.len())
                .filter(|&k| &self.dirs[k] == name)
                .map(|k| (x[k], p2p[k] * UM, rms[k] * UM))
                .collect();
            xs.sort_by(|a, b| a.0.total_cmp(&b.0));
            let c = direction_color(name);
            let line = |y: fn(&(f64, f64, f64)) -> f64| {
                Series::new(
                    format!("sweep {name}"),
                    xs.iter().map(|v| v.0).collect::<Vec<_>>(),
                    xs.iter().map(y).collect::<Vec<_>>(),
                    Style::LineMarkers,
                )
                .color(c)
            };
            fr = fr.with_series(line(|v| v.1));
            fr_rms = fr_rms.with_series(line(|v| v.2));
        }
        fr.save(&self.dir.join("frequency_response"))
            .map_err(|e| e.to_string())?;
        fr_rms
            .save(&self.dir.join("frequency_response_rms"))
            .map_err(|e| e.to_string())?;
        Ok(())
    }

    /// One parameter: `bifurcation`, the Poincaré DTE of every point against the parameter.
    fn bifurcation(&self, figure: &dyn Fn(String, &str) -> Figure) -> Result<(), String> {
        let key = &self.m.spec.axis.key;
        let pc = read_table(&self.dir.join("poincare.csv")).map_err(|e| e.to_string())?;
        let px = pc.numbers(key);
        let pd = pc.numbers("dte");
        let pdir = pc.texts("direction");
        let mut by: HashMap<&str, (Vec<f64>, Vec<f64>)> = HashMap::new();
        for k in 0..px.len() {
            let e = by.entry(pdir[k].as_str()).or_default();
            e.0.push(px[k]);
            e.1.push(pd[k] * UM);
        }
        let section = self.m.spec.period_test.section.name();
        let mut bif = figure(
            format!("bifurcation diagram: Poincaré DTE once per {section} period"),
            "Poincaré DTE δ [µm]",
        );
        for name in self.names {
            if let Some((a, b)) = by.remove(name.as_str()) {
                bif = bif.with_series(
                    Series::dots(format!("sweep {name}"), a, b).color(direction_color(name)),
                );
            }
        }
        bif.save(&self.dir.join("bifurcation"))
            .map_err(|e| e.to_string())?;
        Ok(())
    }
}

#[cfg(test)]
mod label_tests {
    use super::label_of;

    #[test]
    fn swept_keys_are_labelled_with_quantity_and_unit() {
        assert_eq!(label_of("load.input_speed_rpm"), "input speed ω1 [rpm]");
        assert_eq!(label_of("mesh.backlash"), "backlash half-clearance b0 [m]");
        assert_eq!(
            label_of("pinion.eccentricity"),
            "pinion mass eccentricity ρ [m]"
        );
        assert_eq!(label_of("gear.face_width"), "gear face width L [m]");
        assert_eq!(label_of("nonsense"), "nonsense");
    }
}
