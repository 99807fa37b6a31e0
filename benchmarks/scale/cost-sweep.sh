#!/bin/sh
# Cost growth (issue 12): FoliatedRepMap's roadmap size, build, lead and update time and peak
# memory against the grasp count and the GMM's K, one `foliated bench` process per (K, grasps)
# so that each run's peak memory is its own.
#
#   benchmarks/scale/cost-sweep.sh [ROBOT] [OUT]
#
# ROBOT: fetch (default) or ur5. GMMS, GRASPS, TASKS, PLANNERS and TRIALS may be set in the
# environment; a GMM of a recipe must be made first (`foliated gmm recipes`). The summary, one
# row per (K, grasps, task, planner), is written to OUT/cost.md (OUT default out/cost-ROBOT).
set -eu
robot=${1:-fetch}
out=${2:-out/cost-$robot}
case $robot in
fetch) gmms=${GMMS:-"fetch-k91-refit fetch-k262-refit"} ;;
ur5) gmms=${GMMS:-"ur5-k127-refit ur5-k275-refit"} ;;
*) echo "cost-sweep: robot \`$robot\`: expected fetch or ur5" >&2; exit 2 ;;
esac
grasps=${GRASPS:-"50 150 300 500"}
tasks=${TASKS:-slide_cup,rearrange_shelf}
planners=${PLANNERS:-repmap,repmap-dynamic}
trials=${TRIALS:-5}
foliated=${FOLIATED:-foliated}
mkdir -p "$out"
summary=$out/cost.md
{
    echo "# Cost growth: $robot, tasks $tasks, planners $planners, $trials trial(s) per cell"
    echo
    echo "| GMM | Grasps | Robot | Task | Planner | Nodes | Build | Lead | Update | Motion | Planning | Lead + update | Peak memory |"
    echo "|---|---:|---|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"
} >"$summary"
for g in $gmms; do
    for n in $grasps; do
        dir=$out/$g-g$n
        echo "cost-sweep: $g, $n grasps -> $dir" >&2
        "$foliated" bench --robot "$robot" --tasks "$tasks" --planners "$planners" \
            --trials "$trials" --gmm "$g" --grasps "$n" --resume --out "$dir" >/dev/null
        # The rows of table.md's "Where the time goes", prefixed with the GMM and the count.
        sed -n '/^## Where the time goes/,$p' "$dir/table.md" | grep "^| $robot |" |
            sed "s/^| /| $g | $n | /" >>"$summary"
    done
done
echo "cost-sweep: wrote $summary" >&2
