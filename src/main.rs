use clap::Parser;
use multicontact::cli::{install_interrupt_handler, run, Cli};

fn main() {
    // clap exits 2 on usage errors and 0 on --help, as DESIGN.md asks.
    let cli = Cli::parse();
    install_interrupt_handler();
    let code = match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            e.exit_code()
        }
    };
    std::process::exit(code);
}
