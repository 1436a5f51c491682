//! A tiny command-line parser for the examples: `--name value`, `--name=value` and bare
//! `--flag`s, declared up front so that a typo is an error and `--help` can list them.

use std::collections::HashMap;
use std::str::FromStr;

/// One accepted option.
#[derive(Clone, Copy, Debug)]
pub struct Opt {
    /// The option, with its dashes: `"--width"`.
    pub name: &'static str,
    /// Whether it takes a value (`--width 512`) or is a bare flag (`--quick`).
    pub takes_value: bool,
    /// One line of help, including the default.
    pub help: &'static str,
}

/// `--width`, image width, default 512 (read with [`Args::size`]).
pub const WIDTH: Opt = Opt {
    name: "--width",
    takes_value: true,
    help: "image width (default 512)",
};

/// `--height`, image height, default 512 (read with [`Args::size`]).
pub const HEIGHT: Opt = Opt {
    name: "--height",
    takes_value: true,
    help: "image height (default 512)",
};

/// `--out`, the output folder, default `out`.
pub const OUT: Opt = Opt {
    name: "--out",
    takes_value: true,
    help: "output folder (default out)",
};

/// Parsed options: the values given, the flags set, and the command line as typed.
#[derive(Clone, Debug)]
pub struct Args {
    values: HashMap<&'static str, String>,
    flags: Vec<&'static str>,
    /// The program and its arguments, joined by spaces (for reports).
    pub command_line: String,
}

impl Args {
    /// Parses `std::env::args()` against `opts`. `--help` (or `-h`) prints the usage and exits
    /// with status 0; an unknown option or a missing value prints the usage and exits with 2.
    pub fn parse(about: &str, opts: &[Opt]) -> Args {
        let argv: Vec<String> = std::env::args().collect();
        match Args::parse_from(&argv, opts) {
            Ok(Some(args)) => args,
            Ok(None) => {
                println!("{about}\n\n{}", usage(&argv[0], opts));
                std::process::exit(0);
            }
            Err(message) => {
                eprintln!("error: {message}\n\n{}", usage(&argv[0], opts));
                std::process::exit(2);
            }
        }
    }

    /// Parses `argv` (program name first). `Ok(None)` means `--help` was asked for.
    pub fn parse_from(argv: &[String], opts: &[Opt]) -> Result<Option<Args>, String> {
        let mut values = HashMap::new();
        let mut flags = Vec::new();
        let mut it = argv.iter().skip(1);
        while let Some(arg) = it.next() {
            if arg == "--help" || arg == "-h" {
                return Ok(None);
            }
            let (name, inline) = match arg.split_once('=') {
                Some((n, v)) => (n, Some(v.to_string())),
                None => (arg.as_str(), None),
            };
            let opt = opts
                .iter()
                .find(|o| o.name == name)
                .ok_or_else(|| format!("unknown option {arg:?}"))?;
            if opt.takes_value {
                let value = match inline {
                    Some(v) => v,
                    None => it
                        .next()
                        .cloned()
                        .ok_or_else(|| format!("{name} needs a value"))?,
                };
                values.insert(opt.name, value);
            } else if inline.is_some() {
                return Err(format!("{name} takes no value"));
            } else {
                flags.push(opt.name);
            }
        }
        Ok(Some(Args {
            values,
            flags,
            command_line: argv.join(" "),
        }))
    }

    /// The value of `name` parsed as `T`, or `default` when it was not given. Exits with status
    /// 2 and a message when the value does not parse.
    pub fn value<T: FromStr>(&self, name: &str, default: T) -> T {
        match self.values.get(name) {
            None => default,
            Some(v) => v.parse().unwrap_or_else(|_| {
                eprintln!("error: {name}: cannot parse {v:?}");
                std::process::exit(2)
            }),
        }
    }

    /// Whether `name` was given a value on the command line.
    pub fn has(&self, name: &str) -> bool {
        self.values.contains_key(name)
    }

    /// `--width` and `--height` ([`WIDTH`], [`HEIGHT`]), each `default` when not given.
    pub fn size(&self, default: u32) -> (u32, u32) {
        (
            self.value("--width", default),
            self.value("--height", default),
        )
    }

    /// Whether the bare flag `name` was given.
    pub fn flag(&self, name: &str) -> bool {
        self.flags.contains(&name)
    }
}

/// The usage text: one line per option.
pub fn usage(program: &str, opts: &[Opt]) -> String {
    let mut s = format!("usage: {program} [options]\n");
    for o in opts {
        let left = if o.takes_value {
            format!("{} VALUE", o.name)
        } else {
            o.name.to_string()
        };
        s += &format!("  {left:<18} {}\n", o.help);
    }
    s
}
