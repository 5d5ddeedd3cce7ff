//! The `halfway` command line: argument types, value parsers and the render job.

pub mod args;
pub mod batch;
pub mod cameras;
pub mod dataset;
pub mod flow;
pub mod golden;
pub mod huge_pages;
pub mod info;
pub mod objects;
pub mod probe;
pub mod progress;
pub mod render;
pub mod sidecar;
pub mod values;

/// The message of `error` and its causes, each said once: `a: b: c`. Library errors already
/// name their cause in their own text (`out/x.png: Permission denied`), and anyhow's `{:#}`
/// would repeat it after them.
pub fn message(error: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in error.chain() {
        let part = cause.to_string();
        if !text.contains(&part) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&part);
        }
    }
    text
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        let io = std::io::Error::from(std::io::ErrorKind::NotFound);
        let output = halfway::OutputError::Io { path: "out/a.png".into(), source: io };
        let e = anyhow::Error::new(output).context("spheres.gltf view 0");
        assert_eq!(
            super::message(&e),
            format!("spheres.gltf view 0: out/a.png: {}", std::io::Error::from(std::io::ErrorKind::NotFound))
        );
        let plain = anyhow::anyhow!("inner").context("outer");
        assert_eq!(super::message(&plain), "outer: inner");
    }
}
