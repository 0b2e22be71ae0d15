//! One operator drives the cell at a time: the page that took control runs programs, jogs and
//! teaches; the others watch until it releases control (or closes). Stop is every page's:
//! whoever sees the arm about to hit something must be able to stop it.

use std::sync::Mutex;
use tokio::sync::watch;

#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Holder {
    pub page: u64,
    /// Who it is, as the page says it (e.g. "operator at 127.0.0.1:51234").
    pub label: String,
}

pub(crate) struct Control {
    holder: Mutex<Option<Holder>>,
    /// The holder as it changes, for every page's banner.
    changed: watch::Sender<Option<Holder>>,
}

impl Default for Control {
    fn default() -> Self {
        Self {
            holder: Mutex::new(None),
            changed: watch::channel(None).0,
        }
    }
}

impl Control {
    /// Control for `page`, unless another page holds it (then that one).
    pub fn take(&self, page: u64, label: &str) -> Result<(), Holder> {
        let mut h = self.holder.lock().unwrap_or_else(|e| e.into_inner());
        match &*h {
            Some(other) if other.page != page => Err(other.clone()),
            _ => {
                *h = Some(Holder {
                    page,
                    label: label.into(),
                });
                self.changed.send_replace(h.clone());
                Ok(())
            }
        }
    }

    /// Gives control back, if `page` holds it.
    pub fn release(&self, page: u64) {
        let mut h = self.holder.lock().unwrap_or_else(|e| e.into_inner());
        if h.as_ref().is_some_and(|x| x.page == page) {
            *h = None;
            self.changed.send_replace(None);
        }
    }

    pub fn holds(&self, page: u64) -> bool {
        self.holder
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .as_ref()
            .is_some_and(|h| h.page == page)
    }

    pub fn watch(&self) -> watch::Receiver<Option<Holder>> {
        self.changed.subscribe()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_page_cannot_take_control_until_the_first_releases_it() {
        let c = Control::default();
        c.take(1, "first").unwrap();
        assert_eq!(c.take(2, "second").unwrap_err().label, "first");
        assert!(c.holds(1) && !c.holds(2));
        c.release(2);
        assert!(c.holds(1), "only the holder releases");
        c.release(1);
        c.take(2, "second").unwrap();
        assert!(c.holds(2));
    }
}
