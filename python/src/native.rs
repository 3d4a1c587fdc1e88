//! `Model.compile()`: the model's generated C, built once into a shared library with the
//! machine's C compiler and kept in a cache keyed by the hash of everything that goes into it
//! (the C, the shim, the compiler and its flags). A shim of batch loops around the generated
//! functions is printed here, so that a batch of states costs one call from Rust.
//!
//! The cache is `UNICYCLE_CACHE`, else `$XDG_CACHE_HOME/unicycle`, else `~/.cache/unicycle`.
//! A library is built in a private temporary folder and renamed into place, so a reader never
//! sees half of one, and two processes building the same model both end with a whole one.

use std::path::{Path, PathBuf};
use std::process::Command;

use libloading::{Library, Symbol};

/// The generated C of one model, and its sizes.
pub struct Source {
    /// The C identifier prefix (`cart_pole`).
    pub prefix: String,
    pub header: String,
    pub code: String,
    pub nq: usize,
    pub nv: usize,
    pub ni: usize,
    pub params: Vec<String>,
}

/// The batch loops around the generated functions. Each returns -1, or the index of the
/// first state whose function returned an error (its code in `*code`).
fn shim(s: &Source) -> String {
    let p = &s.prefix;
    let (nq, nv, ni) = (s.nq, s.nv, s.ni.max(1));
    format!(
        r#"/* Batch loops around {p}.c (printed by the unicycle Python package). */
#include <stddef.h>
#include "{p}.h"

size_t uc_model_size(void) {{ return sizeof({p}_model); }}
int uc_init(void *m, const double *params) {{ return {p}_init(({p}_model *)m, params); }}
const char *uc_param_name(int i) {{ return {p}_param_names(i); }}

long uc_forward_dynamics(const void *m, long n, const double *q, const double *u,
                         const double *tau, double *out, int *code) {{
    for (long k = 0; k < n; k++) {{
        int r = {p}_forward_dynamics((const {p}_model *)m, q + k * {nq}, u + k * {nv},
                                     tau + k * {ni}, out + k * {nv});
        if (r != 0) {{ *code = r; return k; }}
    }}
    return -1;
}}

void uc_inverse_dynamics(const void *m, long n, const double *q, const double *u,
                         const double *udot, double *out) {{
    for (long k = 0; k < n; k++)
        {p}_inverse_dynamics((const {p}_model *)m, q + k * {nq}, u + k * {nv}, udot + k * {nv},
                             out + k * {nv});
}}

void uc_mass_matrix(const void *m, long n, const double *q, double *out) {{
    for (long k = 0; k < n; k++)
        {p}_mass_matrix((const {p}_model *)m, q + k * {nq}, out + k * {nv} * {nv});
}}
"#
    )
}

/// The compiler and its flags: `CC` (else `cc`), optimized for this machine.
fn compiler() -> (String, Vec<&'static str>) {
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    (
        cc,
        vec!["-O2", "-march=native", "-std=c99", "-shared", "-fPIC"],
    )
}

fn cache_root() -> Result<PathBuf, String> {
    if let Some(p) = std::env::var_os("UNICYCLE_CACHE") {
        return Ok(PathBuf::from(p));
    }
    if let Some(p) = std::env::var_os("XDG_CACHE_HOME").map(PathBuf::from) {
        if p.is_absolute() {
            return Ok(p.join("unicycle"));
        }
    }
    match std::env::var_os("HOME") {
        Some(h) => Ok(PathBuf::from(h).join(".cache").join("unicycle")),
        None => Err("no cache folder: set UNICYCLE_CACHE (or HOME)".into()),
    }
}

/// A compiled model's library, loaded.
pub struct Native {
    /// Kept open while the function pointers below are in use.
    _lib: Library,
    size: usize,
    init: Init,
    param_name: ParamName,
    forward: Forward,
    inverse: Inverse,
    mass: Mass,
    pub path: PathBuf,
}

type Init = unsafe extern "C" fn(*mut u8, *const f64) -> i32;
type ParamName = unsafe extern "C" fn(i32) -> *const std::ffi::c_char;
type Forward = unsafe extern "C" fn(
    *const u8,
    i64,
    *const f64,
    *const f64,
    *const f64,
    *mut f64,
    *mut i32,
) -> i64;
type Inverse = unsafe extern "C" fn(*const u8, i64, *const f64, *const f64, *const f64, *mut f64);
type Mass = unsafe extern "C" fn(*const u8, i64, *const f64, *mut f64);

impl Native {
    /// The library of `s`, built unless the cache has it.
    pub fn build(s: &Source) -> Result<Native, String> {
        let (cc, flags) = compiler();
        let shim = shim(s);
        let key = unicycle_codegen::registry::sha256_hex(&format!(
            "{cc}\0{}\0{}\0{}\0{shim}",
            flags.join(" "),
            s.header,
            s.code
        ));
        let root = cache_root()?;
        let dir = root.join(&key[..24]);
        let lib = dir.join(format!("lib{}.so", s.prefix));
        if !lib.is_file() {
            compile(&root, &dir, &lib, s, &shim, &cc, &flags)?;
        }
        // SAFETY: the library is ours, built from the generated C and the shim above; loading
        // it runs no initializers of its own.
        let lib_handle = unsafe { Library::new(&lib) }
            .map_err(|e| format!("{}: cannot load the compiled model: {e}", lib.display()))?;
        // SAFETY: each symbol has the signature the shim above prints for it.
        let native = unsafe {
            fn get<T: Copy>(lib: &Library, name: &[u8], path: &Path) -> Result<T, String> {
                // SAFETY: the caller names the symbol's true type.
                unsafe { lib.get::<T>(name) }
                    .map(|s: Symbol<T>| *s)
                    .map_err(|e| format!("{}: {e}", path.display()))
            }
            let size: unsafe extern "C" fn() -> usize = get(&lib_handle, b"uc_model_size", &lib)?;
            Native {
                size: size(),
                init: get(&lib_handle, b"uc_init", &lib)?,
                param_name: get(&lib_handle, b"uc_param_name", &lib)?,
                forward: get(&lib_handle, b"uc_forward_dynamics", &lib)?,
                inverse: get(&lib_handle, b"uc_inverse_dynamics", &lib)?,
                mass: get(&lib_handle, b"uc_mass_matrix", &lib)?,
                _lib: lib_handle,
                path: lib,
            }
        };
        // The C's parameters must be the model's, in its order.
        for (i, want) in s.params.iter().enumerate() {
            let got = native.param_name(i)?;
            if &got != want {
                return Err(format!(
                    "{}: parameter {i} of the compiled model is '{got}', the model's is '{want}'",
                    native.path.display()
                ));
            }
        }
        Ok(native)
    }

    fn param_name(&self, i: usize) -> Result<String, String> {
        // SAFETY: the shim's signature; the C returns a static string or NULL.
        unsafe {
            let p = (self.param_name)(i as i32);
            if p.is_null() {
                return Ok(String::new());
            }
            Ok(std::ffi::CStr::from_ptr(p).to_string_lossy().into_owned())
        }
    }

    /// The model struct for these parameter values, as the C's `<m>_init` fills it.
    pub fn instance(&self, params: &[f64]) -> Result<Vec<u64>, String> {
        let mut m = vec![0u64; self.size.div_ceil(8).max(1)];
        let p = if params.is_empty() {
            &[0.0][..]
        } else {
            params
        };
        // SAFETY: `m` holds `uc_model_size()` bytes, 8-aligned; `p` holds every parameter.
        let r = unsafe { (self.init)(m.as_mut_ptr() as *mut u8, p.as_ptr()) };
        match r {
            0 => Ok(m),
            r => Err(format!(
                "the compiled model refuses these parameters (code {r})"
            )),
        }
    }

    /// Batched forward dynamics: `Err((state index, code))` at the first that fails.
    pub fn forward_dynamics(
        &self,
        m: &[u64],
        n: usize,
        q: &[f64],
        u: &[f64],
        tau: &[f64],
        out: &mut [f64],
    ) -> Result<(), (usize, i32)> {
        let mut code = 0;
        // SAFETY: every slice holds `n` states of the model's sizes (checked by the caller).
        let k = unsafe {
            (self.forward)(
                m.as_ptr() as *const u8,
                n as i64,
                q.as_ptr(),
                u.as_ptr(),
                tau.as_ptr(),
                out.as_mut_ptr(),
                &mut code,
            )
        };
        match k {
            k if k < 0 => Ok(()),
            k => Err((k as usize, code)),
        }
    }

    pub fn inverse_dynamics(
        &self,
        m: &[u64],
        n: usize,
        q: &[f64],
        u: &[f64],
        udot: &[f64],
        out: &mut [f64],
    ) {
        // SAFETY: as for `forward_dynamics`.
        unsafe {
            (self.inverse)(
                m.as_ptr() as *const u8,
                n as i64,
                q.as_ptr(),
                u.as_ptr(),
                udot.as_ptr(),
                out.as_mut_ptr(),
            )
        }
    }

    pub fn mass_matrix(&self, m: &[u64], n: usize, q: &[f64], out: &mut [f64]) {
        // SAFETY: as for `forward_dynamics`.
        unsafe {
            (self.mass)(
                m.as_ptr() as *const u8,
                n as i64,
                q.as_ptr(),
                out.as_mut_ptr(),
            )
        }
    }
}

/// Writes the sources and compiles them in a temporary folder under the cache, then moves
/// the folder into place.
fn compile(
    root: &Path,
    dir: &Path,
    lib: &Path,
    s: &Source,
    shim: &str,
    cc: &str,
    flags: &[&str],
) -> Result<(), String> {
    let io = |p: &Path, e: std::io::Error| format!("{}: {e}", p.display());
    std::fs::create_dir_all(root).map_err(|e| io(root, e))?;
    let tmp = root.join(format!(
        ".build-{}-{}",
        std::process::id(),
        dir.file_name()
            .map_or_else(String::new, |f| f.to_string_lossy().into_owned())
    ));
    let _ = std::fs::remove_dir_all(&tmp);
    std::fs::create_dir_all(&tmp).map_err(|e| io(&tmp, e))?;
    let result = (|| {
        let write = |name: String, text: &str| {
            let p = tmp.join(name);
            std::fs::write(&p, text).map_err(|e| io(&p, e))
        };
        write(format!("{}.h", s.prefix), &s.header)?;
        write(format!("{}.c", s.prefix), &s.code)?;
        write("shim.c".into(), shim)?;
        let out_name = lib.file_name().unwrap_or_default();
        let output = Command::new(cc)
            .current_dir(&tmp)
            .args(flags)
            .arg("-o")
            .arg(out_name)
            .arg(format!("{}.c", s.prefix))
            .arg("shim.c")
            .arg("-lm")
            .output()
            .map_err(|e| format!("cannot run the C compiler '{cc}' (set CC): {e}"))?;
        if !output.status.success() {
            return Err(format!(
                "the C compiler '{cc}' failed on the generated code:\n{}",
                String::from_utf8_lossy(&output.stderr)
            ));
        }
        match std::fs::rename(&tmp, dir) {
            Ok(()) => Ok(()),
            // Another process put the same library there first.
            Err(_) if lib.is_file() => Ok(()),
            Err(e) => Err(io(dir, e)),
        }
    })();
    let _ = std::fs::remove_dir_all(&tmp);
    result
}
