//! What the examples share: their one command-line option.

/// `--frames N` from the command line, or `default`; an error names what
/// was wrong.
pub(crate) fn frames_from_args(default: usize) -> Result<usize, String> {
    let mut args = std::env::args().skip(1);
    let mut frames = default;
    while let Some(a) = args.next() {
        match a.as_str() {
            "--frames" => {
                let v = args.next().ok_or("--frames needs a number")?;
                frames = v
                    .parse()
                    .map_err(|_| format!("--frames: `{v}` is not a number"))?;
            }
            other => return Err(format!("unknown argument `{other}` (expected --frames N)")),
        }
    }
    Ok(frames)
}
