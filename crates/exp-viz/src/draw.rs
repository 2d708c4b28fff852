//! Plans and executions drawn like the paper's Figure 4: the map, the planned object path
//! with ghost footprints and outcome ellipses, the robot's transits and pushes, and for an
//! execution the trajectories that really happened and where re-planning was triggered.

use exp_core::{Footprint, Global, Map, Object, Robot, Se2};
use exp_rrt::{Plan, SearchTree};

use crate::scene::{Scene, Style};

/// What to draw beside the map.
#[derive(Debug, Clone, Copy)]
pub struct Figure<'a> {
    /// The map.
    pub map: &'a Map,
    /// The object's footprint.
    pub object: &'a Footprint,
    /// The robot's footprint.
    pub robot: &'a Footprint,
    /// Where the object started.
    pub start: Se2<Global, Object>,
    /// The goal pose.
    pub goal: Se2<Global, Object>,
    /// Goal distance tolerance (drawn as a circle), metres.
    pub goal_tolerance_m: f64,
}

/// Executed trajectories, for [`execution_scene`].
#[derive(Debug, Clone, Default)]
pub struct Executed {
    /// The object's observed global poses over time.
    pub object: Vec<Se2<Global, Object>>,
    /// The robot's observed global poses over time.
    pub robot: Vec<Se2<Global, Robot>>,
    /// Object poses where a re-plan was triggered.
    pub replans: Vec<Se2<Global, Object>>,
}

const PX_PER_M: f64 = 48.0;

fn base(fig: &Figure<'_>, title: &str) -> Scene {
    let mut s = Scene::of_map(fig.map, PX_PER_M);
    s.title(title);
    s
}

fn xy<B>(p: &Se2<Global, B>) -> [f64; 2] {
    [p.x(), p.y()]
}

fn start_goal(s: &mut Scene, fig: &Figure<'_>) {
    let start = Style::filled("#ffd27f", "#b37400", 0.9);
    let goal = Style::filled("#9be29b", "#1f7a1f", 0.8);
    s.footprint(fig.object, &fig.start, &start);
    s.footprint(fig.object, &fig.goal, &goal);
    s.circle(
        xy(&fig.goal),
        fig.goal_tolerance_m,
        &Style::line("#1f7a1f", 1.5).dashed(4.0, 3.0),
    );
    s.label(
        [fig.start.x() + 0.45, fig.start.y() + 0.45],
        "start",
        13.0,
        "#b37400",
    );
    s.label(
        [fig.goal.x() + 0.45, fig.goal.y() + 0.45],
        "goal",
        13.0,
        "#1f7a1f",
    );
    s.legend_entry(start, "object at start");
    s.legend_entry(goal, "goal (0.2 m circle)");
}

/// Adds one plan: transits, robot pushes, the object path, ghosts and 2-sigma ellipses.
fn add_plan(s: &mut Scene, fig: &Figure<'_>, plan: &Plan, faded: bool) {
    let k = if faded { 0.35 } else { 1.0 };
    let mut transit = Style::line("#2e8b57", 1.3).dashed(5.0, 4.0);
    let mut push = Style::line("#e07b00", 1.6);
    let mut path = Style::line("#e0559b", 3.0);
    let mut ghost = Style::filled("#6fa8dc", "#1d4e89", 0.28);
    let mut ellipse = Style::line("#d62728", 1.3);
    for st in [&mut transit, &mut push, &mut path, &mut ghost, &mut ellipse] {
        st.opacity *= k;
    }
    for step in &plan.steps {
        let t: Vec<[f64; 2]> = step.transit.iter().map(xy).collect();
        s.polyline(&t, &transit);
        let r: Vec<[f64; 2]> = step.robot_path.iter().map(xy).collect();
        s.polyline(&r, &push);
    }
    let mut obj: Vec<[f64; 2]> = Vec::new();
    for step in &plan.steps {
        obj.extend(step.object_path.iter().map(xy));
    }
    s.polyline(&obj, &path);
    for step in &plan.steps {
        s.footprint(fig.object, &step.expected.mean(), &ghost);
        s.ellipse(&step.expected.position_ellipse(2.0), &ellipse);
    }
    if !faded {
        s.legend_entry(path, "planned object path");
        s.legend_entry(ghost, "expected object pose");
        s.legend_entry(ellipse, "2-sigma outcome ellipse");
        s.legend_entry(push, "robot pushing");
        s.legend_entry(transit, "robot transit");
    }
}

/// A plan over its map, optionally over the search tree.
#[must_use]
pub fn plan_scene(
    fig: &Figure<'_>,
    plan: Option<&Plan>,
    tree: Option<&SearchTree>,
    title: &str,
) -> Scene {
    let mut s = base(fig, title);
    if let Some(tree) = tree {
        let edge = Style::line("#c8c8c8", 0.7);
        for (i, parent) in tree.parents.iter().enumerate() {
            if let Some(p) = parent {
                let a = &tree.states[*p as usize];
                let b = &tree.states[i];
                s.polyline(&[xy(a), xy(b)], &edge);
            }
        }
        s.legend_entry(edge, "search tree");
    }
    if let Some(plan) = plan {
        add_plan(&mut s, fig, plan, false);
        let pushes = plan.steps.len();
        s.note(format!("{pushes} pushes, {} tree nodes", plan.stats.nodes));
        s.note(format!(
            "search {:.1} ms, total {:.1} ms",
            plan.stats.search_time.as_secs_f64() * 1e3,
            plan.stats.total_time.as_secs_f64() * 1e3
        ));
    } else {
        s.note("no plan found");
    }
    start_goal(&mut s, fig);
    s
}

/// An execution: every plan made (earlier ones faded), what the object and robot really did,
/// and where re-planning happened.
#[must_use]
pub fn execution_scene(
    fig: &Figure<'_>,
    plans: &[Plan],
    executed: &Executed,
    title: &str,
) -> Scene {
    let mut s = base(fig, title);
    let n = plans.len();
    for (i, plan) in plans.iter().enumerate() {
        add_plan(&mut s, fig, plan, i + 1 != n);
    }
    let robot = Style::line("#7f7f7f", 1.0);
    let object = Style::line("#1d4e89", 2.2);
    let r: Vec<[f64; 2]> = executed.robot.iter().map(xy).collect();
    s.polyline(&r, &robot);
    let o: Vec<[f64; 2]> = executed.object.iter().map(xy).collect();
    s.polyline(&o, &object);
    s.legend_entry(object, "executed object path");
    s.legend_entry(robot, "executed robot path");
    let replan = Style::filled("#d62728", "#7a0000", 0.9);
    for p in &executed.replans {
        s.dot(xy(p), 6.0, &replan);
    }
    if !executed.replans.is_empty() {
        s.legend_entry(replan, "re-plan triggered");
    }
    if let Some(last) = executed.object.last() {
        s.footprint(fig.object, last, &Style::filled("#1d4e89", "#0b2545", 0.55));
    }
    if let Some(last) = executed.robot.last() {
        s.footprint(fig.robot, last, &Style::filled("#bbbbbb", "#444", 0.8));
    }
    start_goal(&mut s, fig);
    s
}
