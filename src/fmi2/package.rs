//! The `.fmu` archive (FMI 2.0.5 §2.3): `modelDescription.xml` at the root, one shared
//! library per platform under `binaries/<platform>/`, and `documentation/` (§2.3:
//! `documentation/index.html` is the entry point; the licences go to
//! `documentation/licenses/`).

use std::io::Write;
use std::path::Path;

use zip::write::SimpleFileOptions;

/// A file inside the archive: its path there (with `/`) and its bytes.
pub struct ArchiveFile {
    pub path: String,
    pub contents: Vec<u8>,
}

/// Writes `fmu_path` with `modelDescription.xml` first, then `files` in order, each
/// parent directory added as its own entry before the first file in it.
pub fn write_fmu(
    fmu_path: &Path,
    model_description: &str,
    files: &[ArchiveFile],
) -> std::io::Result<()> {
    if let Some(dir) = fmu_path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let file = std::fs::File::create(fmu_path)?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("modelDescription.xml", options)?;
    zip.write_all(model_description.as_bytes())?;
    let mut directories: Vec<String> = Vec::new();
    for f in files {
        let mut prefix = String::new();
        for part in f
            .path
            .split('/')
            .collect::<Vec<_>>()
            .split_last()
            .map_or(&[][..], |(_, d)| d)
        {
            prefix.push_str(part);
            prefix.push('/');
            if !directories.contains(&prefix) {
                zip.add_directory(prefix.as_str(), options)?;
                directories.push(prefix.clone());
            }
        }
        zip.start_file(f.path.as_str(), options)?;
        zip.write_all(&f.contents)?;
    }
    zip.finish()?;
    Ok(())
}
