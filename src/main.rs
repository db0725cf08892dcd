use clap::Parser;
use multicontact::cli::{run, Cli};

fn main() {
    // clap exits 2 on usage errors and 0 on --help, as DESIGN.md asks.
    let cli = Cli::parse();
    let code = match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}
