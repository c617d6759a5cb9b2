//! Browser glue with native fallbacks: save a file, open a file, receive dropped files, read and write
//! the URL fragment, and keep the session in eframe's storage.
//!
//! Files arrive asynchronously on the web, so opened and dropped files land in a [`FileInbox`] that the
//! app drains once per frame ([`FileInbox::take`]). Natively everything is synchronous: "open" reads
//! the path in the environment variable [`OPEN_ENV`] (there is no file dialog), downloads are written
//! to the current directory, and the URL fragment does not exist.

use std::cell::RefCell;
use std::path::PathBuf;
use std::rc::Rc;

use super::messages::AppError;
use gpmds::session::Session;
use gpmds::share::{ShareError, decode_session, encode_session};

/// Natively, [`FileInbox::open_picker`] reads the file named by this environment variable.
pub const OPEN_ENV: &str = "GPMDS_OPEN";
/// Storage key of the autosaved session (a [`gpmds::share`] link string).
pub const SESSION_KEY: &str = "gpmds.session";
/// File types offered by the web picker.
pub const ACCEPT: &str = ".json,.mat,.csv";

/// A file's name and contents.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IncomingFile {
    /// File name (no directory).
    pub name: String,
    /// Contents.
    pub bytes: Vec<u8>,
}

/// Opened or dropped files (or why one could not be read), delivered across frames. Cloning shares
/// the same inbox.
#[derive(Debug, Clone, Default)]
pub struct FileInbox {
    slot: Rc<RefCell<Vec<Result<IncomingFile, AppError>>>>,
}

impl FileInbox {
    /// Everything that arrived since the last call, oldest first. Call once per frame. O(files).
    pub fn take(&self) -> Vec<Result<IncomingFile, AppError>> {
        self.slot.try_borrow_mut().map(|mut v| std::mem::take(&mut *v)).unwrap_or_default()
    }

    fn push(&self, item: Result<IncomingFile, AppError>) {
        if let Ok(mut v) = self.slot.try_borrow_mut() {
            v.push(item);
        }
    }

    /// Starts an "open file…" dialog. Web: a hidden `<input type=file accept=".json,.mat,.csv">`; the
    /// chosen file is read and delivered later (and a repaint requested). Native: reads the path in
    /// [`OPEN_ENV`] now, or delivers an error saying how to open files natively.
    pub fn open_picker(&self, ctx: &egui::Context) {
        #[cfg(target_arch = "wasm32")]
        if let Err(e) = web::open_picker(self.clone(), ctx.clone()) {
            self.push(Err(AppError::Io(format!("could not open the file picker: {e}"))));
        }
        #[cfg(not(target_arch = "wasm32"))]
        {
            let _ = ctx;
            match std::env::var_os(OPEN_ENV) {
                Some(path) => self.push(read_path(PathBuf::from(path))),
                None => self.push(Err(AppError::Io(format!(
                    "no file dialog in the native app: drop a file on the window or set {OPEN_ENV}=path"
                )))),
            }
        }
    }

    /// Moves this frame's dropped files (egui's `raw.dropped_files`) into the inbox: read at once
    /// natively (from their path), asynchronously on the web. Call once per frame.
    pub fn collect_dropped(&self, ctx: &egui::Context) {
        let files = ctx.input(|i| i.raw.dropped_files.clone());
        for file in files {
            let name = file_name(file.path());
            #[cfg(not(target_arch = "wasm32"))]
            self.push(
                file.bytes()
                    .map(|bytes| IncomingFile { name: name.clone(), bytes })
                    .map_err(|e| AppError::Io(format!("{name}: {e}"))),
            );
            #[cfg(target_arch = "wasm32")]
            {
                let (inbox, ctx) = (self.clone(), ctx.clone());
                wasm_bindgen_futures::spawn_local(async move {
                    let read = file.bytes_async().await;
                    inbox.push(
                        read.map(|bytes| IncomingFile { name: name.clone(), bytes })
                            .map_err(|e| AppError::Io(format!("{name}: {e}"))),
                    );
                    ctx.request_repaint();
                });
            }
        }
    }
}

fn file_name(path: &std::path::Path) -> String {
    path.file_name().map_or_else(|| "file".to_owned(), |n| n.to_string_lossy().into_owned())
}

#[cfg(not(target_arch = "wasm32"))]
fn read_path(path: PathBuf) -> Result<IncomingFile, AppError> {
    let name = file_name(&path);
    std::fs::read(&path)
        .map(|bytes| IncomingFile { name, bytes })
        .map_err(|e| AppError::Io(format!("could not read {}: {e}", path.display())))
}

/// Keeps only `[A-Za-z0-9._-]` of a file name (others become `_`); empty names become `download`.
pub fn safe_file_name(name: &str) -> String {
    let clean: String = name
        .chars()
        .map(|c| if c.is_ascii_alphanumeric() || matches!(c, '.' | '_' | '-') { c } else { '_' })
        .collect();
    if clean.trim_matches('.').is_empty() { "download".to_owned() } else { clean }
}

/// Saves `bytes` as a file called `name` ([`safe_file_name`]). Web: a Blob, an object URL and a
/// clicked `<a download>`; returns `None`. Native: writes `./name` and returns its path. Errors: [`AppError::Io`].
pub fn download(name: &str, bytes: &[u8]) -> Result<Option<PathBuf>, AppError> {
    let name = safe_file_name(name);
    #[cfg(target_arch = "wasm32")]
    {
        web::download(&name, bytes)?;
        Ok(None)
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        let dir = std::env::current_dir().unwrap_or_else(|_| std::env::temp_dir());
        let path = dir.join(name);
        std::fs::write(&path, bytes)
            .map_err(|e| AppError::Io(format!("could not write {}: {e}", path.display())))?;
        Ok(Some(path))
    }
}

/// The URL fragment without its `#` (web), `None` if empty or natively.
pub fn url_fragment() -> Option<String> {
    #[cfg(target_arch = "wasm32")]
    {
        let hash = web_sys::window()?.location().hash().ok()?;
        let hash = hash.strip_prefix('#').unwrap_or(&hash);
        (!hash.is_empty()).then(|| hash.to_owned())
    }
    #[cfg(not(target_arch = "wasm32"))]
    None
}

/// Replaces the URL fragment with `fragment` (web; `history.replaceState`, so no history entry and no
/// reload). Native: no-op. Errors: [`AppError::Io`].
pub fn set_url_fragment(fragment: &str) -> Result<(), AppError> {
    #[cfg(target_arch = "wasm32")]
    {
        let window = web_sys::window().ok_or_else(|| AppError::Io("no window".to_owned()))?;
        let history = window.history().map_err(|e| AppError::Io(web::describe(&e)))?;
        let url = format!("#{fragment}");
        history
            .replace_state_with_url(&wasm_bindgen::JsValue::NULL, "", Some(&url))
            .map_err(|e| AppError::Io(web::describe(&e)))
    }
    #[cfg(not(target_arch = "wasm32"))]
    {
        let _ = fragment;
        Ok(())
    }
}

/// The session in the URL fragment, if there is one: `None` without a fragment, `Some(Err)` for a
/// bad link (show the message, keep the current session).
pub fn session_from_url() -> Option<Result<Session, ShareError>> {
    url_fragment().map(|f| decode_session(&f))
}

/// Writes `session` into the URL fragment as a [`gpmds::share`] link. Errors: [`AppError::Io`].
pub fn session_to_url(session: &Session) -> Result<(), AppError> {
    set_url_fragment(&encode_session(session))
}

/// Autosaves `session` under [`SESSION_KEY`] (call from `eframe::App::save`). O(session size).
pub fn save_session(storage: &mut dyn eframe::Storage, session: &Session) {
    storage.set_string(SESSION_KEY, encode_session(session));
}

/// Storage key of the 3-D view's session (the 2-D one keeps [`SESSION_KEY`], so neither overwrites
/// the other) and of the view shown last (`"2d"` / `"3d"`).
pub const SPACE_KEY: &str = "gpmds.session3d";
/// See [`SPACE_KEY`].
pub const VIEW_KEY: &str = "gpmds.view";

/// Autosaves the 3-D view's `session` under [`SPACE_KEY`]. O(session size).
pub fn save_space_session(storage: &mut dyn eframe::Storage, session: &Session) {
    storage.set_string(SPACE_KEY, encode_session(session));
}

/// The autosaved 3-D session, as [`load_session`].
pub fn load_space_session(storage: Option<&dyn eframe::Storage>) -> Option<Result<Session, ShareError>> {
    storage?.get_string(SPACE_KEY).map(|s| decode_session(&s))
}

/// The autosaved session: `None` if there is no storage or nothing saved, `Some(Err)` if the saved
/// text is bad (then start fresh and show the message). Web: localStorage. Native: needs eframe's
/// `persistence` feature (without it `cc.storage` is `None`).
pub fn load_session(storage: Option<&dyn eframe::Storage>) -> Option<Result<Session, ShareError>> {
    storage?.get_string(SESSION_KEY).map(|s| decode_session(&s))
}

#[cfg(target_arch = "wasm32")]
mod web {
    use eframe::wasm_bindgen::closure::Closure;
    use eframe::wasm_bindgen::{JsCast as _, JsValue};
    use wasm_bindgen_futures::JsFuture;

    use super::{ACCEPT, AppError, FileInbox, IncomingFile};

    pub(super) fn describe(v: &JsValue) -> String {
        v.as_string().unwrap_or_else(|| format!("{v:?}"))
    }

    fn document() -> Result<web_sys::Document, AppError> {
        web_sys::window().and_then(|w| w.document()).ok_or_else(|| AppError::Io("no document".to_owned()))
    }

    pub(super) fn download(name: &str, bytes: &[u8]) -> Result<(), AppError> {
        let parts = js_sys::Array::new();
        parts.push(&js_sys::Uint8Array::from(bytes));
        let options = web_sys::BlobPropertyBag::new();
        options.set_type("application/octet-stream");
        let blob = web_sys::Blob::new_with_u8_array_sequence_and_options(&parts, &options)
            .map_err(|e| AppError::Io(describe(&e)))?;
        let url = web_sys::Url::create_object_url_with_blob(&blob).map_err(|e| AppError::Io(describe(&e)))?;
        let anchor = document()?
            .create_element("a")
            .map_err(|e| AppError::Io(describe(&e)))?
            .dyn_into::<web_sys::HtmlAnchorElement>()
            .map_err(|_| AppError::Io("not an <a>".to_owned()))?;
        anchor.set_href(&url);
        anchor.set_download(name);
        anchor.click();
        web_sys::Url::revoke_object_url(&url).map_err(|e| AppError::Io(describe(&e)))
    }

    pub(super) fn open_picker(inbox: FileInbox, ctx: egui::Context) -> Result<(), AppError> {
        let input = document()?
            .create_element("input")
            .map_err(|e| AppError::Io(describe(&e)))?
            .dyn_into::<web_sys::HtmlInputElement>()
            .map_err(|_| AppError::Io("not an <input>".to_owned()))?;
        input.set_type("file");
        input.set_accept(ACCEPT);
        let target = input.clone();
        let on_change = Closure::once_into_js(move || {
            let Some(file) = target.files().and_then(|list| list.get(0)) else { return };
            wasm_bindgen_futures::spawn_local(async move {
                let name = file.name();
                let read = JsFuture::from(file.array_buffer()).await;
                inbox.push(match read {
                    Ok(buffer) => Ok(IncomingFile { name, bytes: js_sys::Uint8Array::new(&buffer).to_vec() }),
                    Err(e) => {
                        Err(AppError::Io(format!("{name}: could not read the file ({})", describe(&e))))
                    }
                });
                ctx.request_repaint();
            });
        });
        input.set_onchange(Some(on_change.unchecked_ref()));
        input.click();
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]
    use super::*;
    use std::collections::HashMap;

    #[derive(Default)]
    struct MemStorage(HashMap<String, String>);

    impl eframe::Storage for MemStorage {
        fn get_string(&self, key: &str) -> Option<String> {
            self.0.get(key).cloned()
        }
        fn set_string(&mut self, key: &str, value: String) {
            self.0.insert(key.to_owned(), value);
        }
        fn remove_string(&mut self, key: &str) {
            self.0.remove(key);
        }
        fn flush(&mut self) {}
    }

    fn session() -> Session {
        use gpmds::demonstration::{DemoParams, TrainingPair};
        use gpmds::dynamics::{BaseDynamics, LinearDynamics};
        let base = BaseDynamics::Linear(LinearDynamics::planar(1.0, 0.0, [0.0, 0.0]).unwrap());
        let mut s = Session::new(base, Default::default(), DemoParams::default()).unwrap();
        let pairs =
            (0..20).map(|k| TrainingPair { x: vec![-0.5 + 0.05 * k as f64, 0.4], xdot: vec![0.6, 0.0] });
        s.add_pairs(pairs.collect()).unwrap();
        s
    }

    #[test]
    fn storage_round_trip_and_bad_saved_text() {
        let mut store = MemStorage::default();
        assert!(load_session(None).is_none());
        assert!(load_session(Some(&store)).is_none());
        let s = session();
        save_session(&mut store, &s);
        let back = load_session(Some(&store)).unwrap().unwrap();
        assert_eq!(back.to_json(), s.to_json());
        eframe::Storage::set_string(&mut store, SESSION_KEY, "s1.garbage!".into());
        assert!(load_session(Some(&store)).unwrap().is_err());
    }

    #[test]
    fn the_2d_and_3d_sessions_and_the_view_come_back_from_their_own_slots() {
        use crate::view3d::ViewKind;
        use eframe::App as _;
        let mut store = MemStorage::default();
        let mut app = crate::GpmdsApp::new();
        app.replace_session(session());
        app.load_fig1();
        app.save(&mut store);
        let (planar, spatial) = (app.session().to_json(), app.space().session().to_json());
        assert_ne!(planar, spatial);
        let back = crate::GpmdsApp::new().restore(Some(&store));
        assert_eq!(back.session().to_json(), planar, "the 2-D session is not overwritten by the 3-D one");
        assert_eq!(back.space().session().to_json(), spatial);
        assert_eq!(back.view_kind(), ViewKind::Spatial);
        // Back in 2-D: saved again, the 3-D slot keeps its session and the view is remembered.
        let mut app = back;
        app.set_view_kind(ViewKind::Planar);
        app.save(&mut store);
        let back = crate::GpmdsApp::new().restore(Some(&store));
        assert_eq!(back.view_kind(), ViewKind::Planar);
        assert_eq!(back.space().session().to_json(), spatial);
        // A bad 3-D slot shows a message and keeps the 2-D session.
        eframe::Storage::set_string(&mut store, SPACE_KEY, "s1.garbage!".into());
        let back = crate::GpmdsApp::new().restore(Some(&store));
        assert_eq!(back.session().to_json(), planar);
        assert!(back.messages().error().is_some());
    }

    #[test]
    fn native_fallbacks() {
        assert_eq!(safe_file_name("../a b/c.json"), ".._a_b_c.json");
        assert_eq!(safe_file_name(".."), "download");
        assert!(url_fragment().is_none() && session_from_url().is_none());
        assert!(set_url_fragment("s1.x").is_ok());
        let name = format!("gpmds-share-io-test-{}.bin", std::process::id());
        let path = download(&name, b"abc").unwrap().unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"abc");
        std::fs::remove_file(path).unwrap();
        let inbox = FileInbox::default();
        assert!(inbox.take().is_empty());
        inbox.push(Err(AppError::Io("x".to_owned())));
        assert_eq!(inbox.clone().take(), vec![Err(AppError::Io("x".to_owned()))]);
        assert!(inbox.take().is_empty());
    }
}
