//! The `.fmu` archive (FMI 2.0.5 §2.3): `modelDescription.xml` at the root and the
//! shared library as `binaries/linux64/<modelIdentifier>.so`.

use std::io::Write;
use std::path::Path;

use zip::write::SimpleFileOptions;

/// Writes `fmu_path` from the model description text and the built shared library.
pub fn write_fmu(
    fmu_path: &Path,
    model_identifier: &str,
    model_description: &str,
    shared_library: &Path,
) -> std::io::Result<()> {
    let binary = std::fs::read(shared_library)?;
    if let Some(dir) = fmu_path.parent() {
        std::fs::create_dir_all(dir)?;
    }
    let file = std::fs::File::create(fmu_path)?;
    let mut zip = zip::ZipWriter::new(file);
    let options = SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    zip.start_file("modelDescription.xml", options)?;
    zip.write_all(model_description.as_bytes())?;
    zip.add_directory("binaries/", options)?;
    zip.add_directory("binaries/linux64/", options)?;
    zip.start_file(format!("binaries/linux64/{model_identifier}.so"), options)?;
    zip.write_all(&binary)?;
    zip.finish()?;
    Ok(())
}
