//! The clips the browser lists: the dataset's motion files (`dataset::sources::catalogue`), imported on
//! demand on a worker thread with their derived variants, plus the user's own files. No egui here: the
//! worker wakes the UI through the `wake` callback.
//!
//! Items are only ever appended, so an item's index stays valid while its import runs.

use std::path::PathBuf;
use std::sync::Arc;

use crate::body::BodyModel;
use crate::dataset::library::{self, EntryReport};
use crate::dataset::sources::{self, SourceFile, Split};
use crate::motion::clip::Clip;

use super::motion_file::{self, PickedFile};

/// Where `../shared/data` is: `SCENEWALK_DATA` when set.
pub fn data_root() -> PathBuf {
    std::env::var_os("SCENEWALK_DATA").map_or_else(|| PathBuf::from("../shared/data"), PathBuf::from)
}

pub enum ItemState {
    /// In the catalogue, not imported yet.
    Listed,
    Loading,
    Ready(Arc<Clip>),
    Failed(String),
}

pub struct ClipItem {
    pub dataset: String,
    pub content: String,
    pub label: String,
    pub source: Option<SourceFile>,
    /// The item this one was derived from.
    pub derived_from: Option<usize>,
    pub split: Option<Split>,
    /// How a derived clip came out (support height, penetration), for the metadata view.
    pub note: Option<String>,
    pub state: ItemState,
}

pub enum Catalogue {
    NotListed,
    Listing,
    Listed,
    /// No dataset here; the message says where it looked and what to do.
    Unavailable(String),
}

/// A finished import: the clip and what was derived from it.
type Imported = Result<(Clip, Vec<library::Entry>), String>;

enum Event {
    Catalogue(Vec<SourceFile>),
    Imported { index: usize, result: Imported },
    UserFile(Result<Clip, String>),
}

pub struct ClipLibrary {
    pub root: PathBuf,
    pub items: Vec<ClipItem>,
    pub catalogue: Catalogue,
    /// The item the user picked last: it plays once it is ready.
    pub selected: Option<usize>,
    /// The last user-file failure, shown until the next pick.
    pub file_error: Option<String>,
    pub user_file_loading: bool,
    tx: std::sync::mpsc::Sender<Event>,
    rx: std::sync::mpsc::Receiver<Event>,
    wake: Arc<dyn Fn() + Send + Sync>,
}

impl ClipLibrary {
    pub fn new(root: PathBuf, wake: Arc<dyn Fn() + Send + Sync>) -> ClipLibrary {
        let (tx, rx) = std::sync::mpsc::channel();
        ClipLibrary {
            root,
            items: Vec::new(),
            catalogue: Catalogue::NotListed,
            selected: None,
            file_error: None,
            user_file_loading: false,
            tx,
            rx,
            wake,
        }
    }

    /// Lists the dataset once, off the UI thread (on the web at once: there is no file system, so
    /// the list is empty and says so).
    pub fn ensure_catalogue(&mut self) {
        if !matches!(self.catalogue, Catalogue::NotListed) {
            return;
        }
        self.catalogue = Catalogue::Listing;
        let root = self.root.clone();
        self.spawn(move || Event::Catalogue(sources::catalogue(&root, None)));
    }

    /// Picks item `index`: the clip to play now if it is ready; otherwise its import starts and
    /// [`ClipLibrary::poll`] hands it over when done.
    pub fn select(&mut self, index: usize) -> Option<Arc<Clip>> {
        let item = self.items.get_mut(index)?;
        self.selected = Some(index);
        match &item.state {
            ItemState::Ready(clip) => return Some(clip.clone()),
            ItemState::Loading => {}
            ItemState::Listed | ItemState::Failed(_) => {
                let file = item.source.clone()?;
                item.state = ItemState::Loading;
                self.spawn(move || {
                    let result = guarded(|| {
                        let model = BodyModel::canonical();
                        let entry = library::import(model, &file)?;
                        let derived = library::derive_from(model, &entry, file.content);
                        Ok((entry.clip, derived))
                    });
                    Event::Imported { index, result }
                });
            }
        }
        None
    }

    /// Imports the user's picked files (natively on a worker, on the web at once: one clip is quick).
    pub fn open_user_files(&mut self, files: Vec<PickedFile>) {
        self.file_error = None;
        self.user_file_loading = true;
        let job = move || Event::UserFile(guarded(|| motion_file::import(BodyModel::canonical(), &files)));
        #[cfg(not(target_arch = "wasm32"))]
        self.spawn(job);
        #[cfg(target_arch = "wasm32")]
        {
            let _ = self.tx.send(job());
        }
    }

    /// Takes in what the workers finished; returns the selected clip when it just became ready.
    pub fn poll(&mut self) -> Option<Arc<Clip>> {
        let mut play = None;
        while let Ok(event) = self.rx.try_recv() {
            match event {
                Event::Catalogue(files) => self.add_catalogue(files),
                Event::Imported { index, result } => {
                    let ready = self.finish_import(index, result);
                    if self.selected == Some(index) {
                        play = ready.or(play);
                    }
                }
                Event::UserFile(result) => {
                    self.user_file_loading = false;
                    match result {
                        Ok(clip) => {
                            let clip = Arc::new(clip);
                            self.items.push(ClipItem {
                                dataset: clip.meta.dataset.clone(),
                                content: "opened".into(),
                                label: clip.meta.files.join(" + "),
                                source: None,
                                derived_from: None,
                                split: None,
                                note: None,
                                state: ItemState::Ready(clip.clone()),
                            });
                            self.selected = Some(self.items.len() - 1);
                            play = Some(clip);
                        }
                        Err(e) => self.file_error = Some(e),
                    }
                }
            }
        }
        play
    }

    fn add_catalogue(&mut self, files: Vec<SourceFile>) {
        self.catalogue =
            if files.is_empty() { Catalogue::Unavailable(no_data_message(&self.root)) } else { Catalogue::Listed };
        self.items.extend(files.into_iter().map(|file| ClipItem {
            dataset: file.dataset.to_string(),
            content: file.content_name.clone(),
            label: file.file_name(),
            derived_from: None,
            split: Some(file.split),
            note: None,
            source: Some(file),
            state: ItemState::Listed,
        }));
    }

    /// Marks item `index` done and appends its derived variants; returns its clip when it worked.
    fn finish_import(&mut self, index: usize, result: Imported) -> Option<Arc<Clip>> {
        let item = self.items.get_mut(index)?;
        match result {
            Ok((clip, derived)) => {
                let clip = Arc::new(clip);
                item.state = ItemState::Ready(clip.clone());
                let (dataset, content, split) = (item.dataset.clone(), item.content.clone(), item.split);
                for entry in derived {
                    self.items.push(ClipItem {
                        dataset: dataset.clone(),
                        content: content.clone(),
                        label: entry.clip.name.clone(),
                        source: None,
                        derived_from: Some(index),
                        split,
                        note: derived_note(&entry.report),
                        state: ItemState::Ready(Arc::new(entry.clip)),
                    });
                }
                Some(clip)
            }
            Err(e) => {
                item.state = ItemState::Failed(e);
                None
            }
        }
    }

    /// Items derived from `index`, in the order they were made.
    pub fn children(&self, index: usize) -> impl Iterator<Item = usize> + '_ {
        (0..self.items.len()).filter(move |&i| self.items[i].derived_from == Some(index))
    }

    /// Runs `job` on a worker thread and wakes the UI when its event is in.
    #[cfg(not(target_arch = "wasm32"))]
    fn spawn(&self, job: impl FnOnce() -> Event + Send + 'static) {
        let (tx, wake) = (self.tx.clone(), self.wake.clone());
        std::thread::spawn(move || {
            let _ = tx.send(job());
            wake();
        });
    }

    /// The web has no threads: run now (the empty catalogue and single user clips get here, both quick).
    #[cfg(target_arch = "wasm32")]
    fn spawn(&self, job: impl FnOnce() -> Event + Send + 'static) {
        let _ = self.tx.send(job());
        (self.wake)();
    }
}

#[cfg(not(target_arch = "wasm32"))]
fn no_data_message(root: &std::path::Path) -> String {
    format!(
        "No motion data found in {} (expected its bandai-namco, hdm05 and deepmimic folders); set \
         SCENEWALK_DATA to the data folder, or open a motion file of your own.",
        root.display()
    )
}

#[cfg(target_arch = "wasm32")]
fn no_data_message(_root: &std::path::Path) -> String {
    "The motion dataset is not available in the browser; open a motion file of your own.".into()
}

/// `f`, with a panic in the importers turned into an error message so the item fails visibly
/// instead of loading forever.
fn guarded<T>(f: impl FnOnce() -> Result<T, String>) -> Result<T, String> {
    crate::guard::catch(f).unwrap_or_else(|why| Err(format!("the import failed unexpectedly: {why}")))
}

fn derived_note(report: &EntryReport) -> Option<String> {
    match report {
        EntryReport::Derived { support_height, penetration_fraction, max_penetration, skate, .. } => Some(format!(
            "support at {support_height:.2} m · {:.1}% of body points inside it on average (deepest {:.1} cm) · \
             skate {skate:.2} cm/frame",
            penetration_fraction * 100.0,
            max_penetration * 100.0
        )),
        EntryReport::Retargeted(_) => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Polls until `done` or a minute passes (imports run on worker threads); what became playable.
    fn wait(lib: &mut ClipLibrary, done: impl Fn(&ClipLibrary) -> bool) -> Option<Arc<Clip>> {
        let start = std::time::Instant::now();
        let mut played = None;
        while !done(lib) && start.elapsed().as_secs() < 60 {
            played = lib.poll().or(played);
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        played.or_else(|| lib.poll())
    }

    #[test]
    fn a_missing_dataset_says_so_and_a_bad_file_is_an_error() {
        let mut lib = ClipLibrary::new(PathBuf::from("/nowhere/data"), Arc::new(|| {}));
        lib.ensure_catalogue();
        wait(&mut lib, |l| !matches!(l.catalogue, Catalogue::Listing));
        let Catalogue::Unavailable(why) = &lib.catalogue else { panic!("an empty catalogue is unavailable") };
        assert!(why.contains("/nowhere/data") && why.contains("SCENEWALK_DATA"), "{why}");
        lib.open_user_files(vec![PickedFile { name: "x.bvh".into(), path: None, bytes: b"not a bvh".to_vec() }]);
        assert!(wait(&mut lib, |l| !l.user_file_loading).is_none());
        assert!(lib.file_error.as_deref().is_some_and(|e| e.contains('x')), "{:?}", lib.file_error);
        assert!(lib.items.is_empty() && lib.select(0).is_none());
    }

    #[test]
    fn a_selected_squat_plays_once_imported_and_brings_its_derived_sits() {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../shared/data");
        let mut lib = ClipLibrary::new(root, Arc::new(|| {}));
        lib.ensure_catalogue();
        wait(&mut lib, |l| !matches!(l.catalogue, Catalogue::Listing));
        let Some(squat) = lib.items.iter().position(|i| i.content == "squat1Reps") else {
            eprintln!("skipped: no HDM05 squats under ../shared/data");
            return;
        };
        assert!(lib.select(squat).is_none(), "not imported yet");
        let played = wait(&mut lib, |l| !matches!(l.items[squat].state, ItemState::Loading));
        let clip = played.expect("the selected clip plays when ready");
        assert!(clip.frame_count() > 10 && !clip.is_derived());
        let derived: Vec<usize> = lib.children(squat).collect();
        assert!(!derived.is_empty(), "sit-downs derived from the squat");
        for d in derived {
            let ItemState::Ready(c) = &lib.items[d].state else { panic!("derived clips are ready") };
            assert!(c.is_derived() && lib.items[d].note.is_some());
        }
        assert!(lib.select(squat).is_some(), "a ready clip plays at once");
    }
}
