//! What the examples that read a saved plan share.

use multicontact::planner::PlanFile;
use multicontact::problem::Problem;

/// The plan named by the first argument and its problem. Exits with 2 and `usage` when
/// the argument is missing, and with the error's own code when the plan does not load.
pub fn plan_and_problem(usage: &str) -> (PlanFile, Problem) {
    let Some(path) = std::env::args().nth(1) else {
        eprintln!("usage: {usage}");
        std::process::exit(2);
    };
    let (pf, sc) = match PlanFile::load(std::path::Path::new(&path)) {
        Ok(x) => x,
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
    };
    match Problem::new(sc) {
        Ok(pb) => (pf, pb),
        Err(e) => {
            eprintln!("error: {e}");
            std::process::exit(e.exit_code());
        }
    }
}
