//! What material and light factories get from the scene being built: its
//! textures by name, and a place to report warnings (a factory has no
//! logger of its own when it runs in a plugin).

use crate::error::{suggest, Error, ErrorKind, Result};
use crate::registry::{CheckedParams, SpectrumValue};
use crate::texture::TexParam;
use std::collections::BTreeMap;
use std::sync::{Arc, Mutex};

#[derive(Clone, Default)]
pub struct BuildContext {
    pub textures: BTreeMap<String, TexParam>,
    warnings: Arc<Mutex<Vec<String>>>,
}

impl BuildContext {
    pub fn new(textures: BTreeMap<String, TexParam>) -> BuildContext {
        BuildContext { textures, warnings: Arc::default() }
    }

    /// A spectrum or float-texture parameter as a `TexParam`: a constant,
    /// or a texture the scene defines (an unknown texture name is an error
    /// with a suggestion).
    pub fn tex_param(&self, p: &CheckedParams, name: &str) -> Result<TexParam> {
        match p.spectrum(name) {
            SpectrumValue::Const(c) => Ok(TexParam::constant(c)),
            SpectrumValue::Texture(t) => self.textures.get(&t).cloned().ok_or_else(|| {
                let msg = format!(
                    "parameter '{name}' names texture '{t}', which the scene does not define{}",
                    suggest(&t, self.textures.keys().map(String::as_str))
                );
                Error::new(ErrorKind::UnknownName, msg)
            }),
        }
    }

    /// Reports something the user should know about what was made (the
    /// scene build prefixes where, and logs it once).
    pub fn warn(&self, msg: impl Into<String>) {
        self.warnings.lock().unwrap_or_else(|e| e.into_inner()).push(msg.into());
    }

    /// The warnings reported since the last call.
    pub fn take_warnings(&self) -> Vec<String> {
        std::mem::take(&mut *self.warnings.lock().unwrap_or_else(|e| e.into_inner()))
    }
}
