//! The 3-D page of a solution: `assets/viewer/viewer.html` filled with three.js (vendored,
//! `assets/viewer/three.min.js`, MIT, its licence beside it), the view model ([`super::model`]) as
//! JSON and `assets/viewer/viewer.js`, all inline, so the page needs no network and loads from
//! disk (`file://`), where module scripts and fetches would be refused.
//!
//! `viewer.js` reads the URL hash: `#frame=N` (or `#frame=last`) shows that frame paused,
//! `#frame=N&steps=K` plays K frames from N and pauses; `<pre id="status">` then reads
//! `ok frame=F/LAST segment=S paused` (or `playing`), or `error: ...` when anything on the page failed.

use serde_json::Value;

use super::{model::view_model, ViewError};
use crate::foliation::Problem;
use crate::planners::Segment;
use crate::world::{Scene, World};

const TEMPLATE: &str = include_str!("../../assets/viewer/viewer.html");
const THREE_JS: &str = include_str!("../../assets/viewer/three.min.js");
const VIEWER_JS: &str = include_str!("../../assets/viewer/viewer.js");

/// Text for an HTML element's content.
fn escape_html(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// The page of a view model: the template with its `{{NAME}}` slots filled in one pass (a slot's
/// value is never searched for further slots).
pub fn page(model: &Value) -> String {
    // `<` only occurs inside JSON strings, where `\u003c` means the same: no `</script>` can end
    // the data block early.
    let data = serde_json::to_string(model)
        .unwrap_or_else(|_| "null".to_owned())
        .replace('<', "\\u003c");
    let title = escape_html(model["title"].as_str().unwrap_or("foliated view"));
    let mut out = String::with_capacity(TEMPLATE.len() + THREE_JS.len() + data.len() + 65_536);
    let mut rest = TEMPLATE;
    while let Some(start) = rest.find("{{") {
        out.push_str(&rest[..start]);
        let after = &rest[start + 2..];
        let Some(end) = after.find("}}") else {
            out.push_str(&rest[start..]);
            rest = "";
            break;
        };
        match &after[..end] {
            "TITLE" => out.push_str(&title),
            "THREE" => out.push_str(THREE_JS),
            "DATA" => out.push_str(&data),
            "VIEWER" => out.push_str(VIEWER_JS),
            other => {
                out.push_str("{{");
                out.push_str(other);
                out.push_str("}}");
            }
        }
        rest = &after[end + 2..];
    }
    out.push_str(rest);
    out
}

/// The self-contained HTML page of `segments`, a solution of `problem` in `scene`, titled
/// `caption`.
///
/// # Errors
/// As [`view_model`].
pub fn solution_html(
    world: &mut World,
    scene: &Scene,
    problem: &Problem,
    segments: &[Segment],
    caption: &str,
) -> Result<String, ViewError> {
    Ok(page(&view_model(world, scene, problem, segments, caption)?))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_page_embeds_three_the_data_and_the_viewer_and_data_cannot_close_its_script() {
        let model = serde_json::json!({"title": "a <b> & c", "x": "</script><script>alert(1)"});
        let p = page(&model);
        assert!(p.contains("<title>a &lt;b&gt; &amp; c</title>"));
        assert!(
            p.contains("Copyright 2010-2023 Three.js Authors"),
            "three.js inline"
        );
        assert!(p.contains("JSON.parse(document.getElementById(\"view-data\")"));
        assert!(!p.contains("{{"), "every slot filled");
        assert_eq!(
            p.matches("</script>").count(),
            4,
            "only the page's own scripts close"
        );
        assert!(
            !p.contains("src=\"http") && !p.contains("import "),
            "nothing fetched"
        );
    }
}
