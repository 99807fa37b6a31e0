//! `[start_goal]`: where starts and goals may be (placements of placement foliations) and how
//! many start/goal pairs the problem has.

use serde::Deserialize;

use super::fields::Ctx;
use super::foliations::{self, FoliationSpec};
use crate::foliation::FoliationKind;
use crate::limits;
use crate::tasks::TaskError;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct RawStartGoal {
    foliation: Option<String>,
    start: Option<RawEnd>,
    goal: Option<RawEnd>,
    pairs: Option<usize>,
}

/// A start or goal set: placement indices of `[start_goal].foliation`, or a table naming its own
/// placement foliation.
#[derive(Deserialize)]
#[serde(untagged)]
enum RawEnd {
    Indices(Vec<usize>),
    Set(RawEndSet),
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawEndSet {
    foliation: Option<String>,
    placements: Option<Vec<usize>>,
}

/// Where starts (or goals) may be: placements of one placement foliation.
#[derive(Debug, Clone, PartialEq)]
pub struct EndSetSpec {
    /// The placement foliation.
    pub foliation: usize,
    /// Its placement indices (file order) the start or goal may use.
    pub placements: Vec<usize>,
}

/// The start/goal rule: pairs of a start placement and a different goal placement, each set in
/// its own placement foliation (the same one in the short form).
#[derive(Debug, Clone, PartialEq)]
pub struct StartGoalSpec {
    /// Where a start may be.
    pub start: EndSetSpec,
    /// Where a goal may be.
    pub goal: EndSetSpec,
    /// Number of pairs (trials).
    pub pairs: usize,
}

/// Reads the `[start_goal]` section (`raw`, absent when the file has none) against the task's
/// `foliations`.
pub(super) fn start_goal(
    c: &Ctx<'_>,
    raw: Option<RawStartGoal>,
    foliations: &[FoliationSpec],
) -> Result<StartGoalSpec, TaskError> {
    let find = |field: &str, name: &str| foliations::find(c, foliations, field, name);
    let sg = raw.ok_or_else(|| {
        c.missing(
            "start_goal",
            "[start_goal] with foliation, start, goal, pairs",
        )
    })?;
    let default_foliation = sg.foliation.clone();
    let end = |which: &str, v: Option<RawEnd>| -> Result<EndSetSpec, TaskError> {
        let field = format!("start_goal.{which}");
        let (name, name_field, list, list_field) = match v {
            Some(RawEnd::Set(s)) => (
                s.foliation.or_else(|| default_foliation.clone()),
                format!("{field}.foliation"),
                s.placements,
                format!("{field}.placements"),
            ),
            Some(RawEnd::Indices(v)) => (
                default_foliation.clone(),
                "start_goal.foliation".to_owned(),
                Some(v),
                field.clone(),
            ),
            None => (
                default_foliation.clone(),
                "start_goal.foliation".to_owned(),
                None,
                field.clone(),
            ),
        };
        let name =
            name.ok_or_else(|| c.missing(&name_field, "the name of a placement foliation"))?;
        let fi = find(&name_field, &name)?;
        if foliations[fi].kind != FoliationKind::Placement {
            return Err(c.err(
                &name_field,
                format!("`{name}` is not a placement foliation"),
            ));
        }
        let n = foliations[fi].placements.len();
        let v = list.unwrap_or_else(|| (0..n).collect());
        if v.is_empty() {
            return Err(c.err(&list_field, "expected at least one placement index"));
        }
        c.limit(&list_field, v.len(), limits::MAX_CO_PARAMETERS)?;
        if let Some(bad) = v.iter().find(|i| **i >= n) {
            return Err(c.err(
                &list_field,
                format!("placement {bad} does not exist (`{name}` has {n})"),
            ));
        }
        Ok(EndSetSpec {
            foliation: fi,
            placements: v,
        })
    };
    let start = end("start", sg.start)?;
    let goal = end("goal", sg.goal)?;
    if start.placements.len() == 1 && goal == start {
        return Err(c.err("start_goal.goal", "start and goal must be able to differ"));
    }
    let pairs = c.limit(
        "start_goal.pairs",
        sg.pairs.unwrap_or(50),
        limits::MAX_PAIRS,
    )?;
    if pairs == 0 {
        return Err(c.err("start_goal.pairs", "expected at least 1"));
    }
    Ok(StartGoalSpec { start, goal, pairs })
}
