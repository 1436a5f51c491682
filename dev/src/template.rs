//! The Markdown templates the benches' reports are written from (`dev/templates/*.md`): the
//! prose lives there, the numbers come from the measurements.
//!
//! A template file is a list of named sections. A line `<!-- section NAME -->` starts section
//! NAME; its text is every line up to the next such line (or the end of the file), without the
//! blank lines at its end and the last line break (the code that fills a section adds the line
//! breaks around it, so that sections can be set apart by blank lines). Text before the first
//! section is a comment for whoever edits the file.
//! In a section, `{{key}}` stands for a value the report fills in ([`Template::fill`], or the
//! [`fill!`](crate::fill) macro); every placeholder must be given, and every value given must
//! be used, so the template and the code that fills it cannot drift apart unnoticed.

use std::collections::BTreeMap;
use std::sync::LazyLock;

/// The prose of `examples/report.rs` (`dev/templates/report.md`).
pub static REPORT: LazyLock<Template> =
    LazyLock::new(|| Template::parse("report.md", include_str!("../templates/report.md")));

/// The marker that starts a section: `<!-- section NAME -->`.
const START: &str = "<!-- section ";
const END: &str = " -->";

/// A parsed template file.
#[derive(Clone, Debug)]
pub struct Template {
    /// The file's name, for messages.
    name: &'static str,
    sections: BTreeMap<String, String>,
}

impl Template {
    /// Parses the text of the template file `name`; panics on a section named twice (the files
    /// are part of this crate, read with `include_str!`).
    pub fn parse(name: &'static str, text: &str) -> Template {
        let mut sections = BTreeMap::new();
        let mut current: Option<(String, Vec<&str>)> = None;
        let mut finish = |current: Option<(String, Vec<&str>)>| {
            if let Some((section, mut lines)) = current {
                while lines.last().is_some_and(|l| l.trim().is_empty()) {
                    lines.pop();
                }
                let again = sections.insert(section.clone(), lines.join("\n"));
                assert!(again.is_none(), "{name}: section {section:?} twice");
            }
        };
        for line in text.lines() {
            match line
                .strip_prefix(START)
                .and_then(|rest| rest.strip_suffix(END))
            {
                Some(section) => {
                    finish(current.take());
                    current = Some((section.trim().to_string(), Vec::new()));
                }
                None => {
                    if let Some((_, lines)) = &mut current {
                        lines.push(line);
                    }
                }
            }
        }
        finish(current);
        Template { name, sections }
    }

    /// The text of `section` with no placeholders; panics if it has any or does not exist.
    pub fn text(&self, section: &str) -> String {
        self.fill(section, &[])
    }

    /// The text of `section` with each `{{key}}` replaced by its value in `values`. Panics if
    /// the section does not exist, a placeholder has no value, or a value is not used.
    pub fn fill(&self, section: &str, values: &[(&str, String)]) -> String {
        let text = self
            .sections
            .get(section)
            .unwrap_or_else(|| panic!("{}: no section {section:?}", self.name));
        let mut out = String::with_capacity(text.len());
        let mut used = vec![false; values.len()];
        let mut rest = text.as_str();
        while let Some(open) = rest.find("{{") {
            out += &rest[..open];
            let after = &rest[open + 2..];
            let close = after
                .find("}}")
                .unwrap_or_else(|| panic!("{}: section {section:?}: an unclosed {{{{", self.name));
            let key = &after[..close];
            let k = values
                .iter()
                .position(|(name, _)| *name == key)
                .unwrap_or_else(|| {
                    panic!(
                        "{}: section {section:?}: no value for {{{{{key}}}}}",
                        self.name
                    )
                });
            out += &values[k].1;
            used[k] = true;
            rest = &after[close + 2..];
        }
        out += rest;
        if let Some(k) = used.iter().position(|u| !u) {
            panic!(
                "{}: section {section:?} has no {{{{{}}}}}",
                self.name, values[k].0
            );
        }
        out
    }

    /// The names of the sections, sorted.
    pub fn sections(&self) -> impl Iterator<Item = &str> {
        self.sections.keys().map(String::as_str)
    }
}

/// `template.fill(section, &[("key", value.to_string()), …])` as
/// `fill!(template, section, key = value, …)`: each value is anything `Display`.
#[macro_export]
macro_rules! fill {
    ($template:expr, $section:expr $(, $key:ident = $value:expr)* $(,)?) => {
        $template.fill($section, &[$((stringify!($key), ($value).to_string())),*])
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "A comment.\n<!-- section a -->\nHello {{who}}, {{n}} times.\n\n<!-- section b -->\nplain\n";

    #[test]
    fn sections_are_filled() {
        let t = Template::parse("test", TEXT);
        assert_eq!(t.sections().collect::<Vec<_>>(), ["a", "b"]);
        assert_eq!(fill!(t, "a", who = "you", n = 2), "Hello you, 2 times.");
        assert_eq!(t.text("b"), "plain");
    }

    #[test]
    #[should_panic(expected = "no value for {{n}}")]
    fn a_missing_value_panics() {
        fill!(Template::parse("test", TEXT), "a", who = "you");
    }

    #[test]
    #[should_panic(expected = "has no {{extra}}")]
    fn an_unused_value_panics() {
        fill!(Template::parse("test", TEXT), "b", extra = 1);
    }
}
