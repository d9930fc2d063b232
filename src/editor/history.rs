//! What a person edits (the editor's [`super::edit::CharacterEdit`]), with every change to
//! it kept for undo and redo. A drag is one change however many steps it takes.

/// Something edited, as it now is and as it was before each change.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Edits<T> {
    current: T,
    /// What it was before each change, the latest last.
    undo: Vec<T>,
    /// What was undone, the latest last; any new change clears it.
    redo: Vec<T>,
    /// What it was before the drag in progress.
    drag_start: Option<T>,
}

impl<T: Clone + PartialEq> Edits<T> {
    pub fn new(current: T) -> Self {
        Edits {
            current,
            undo: Vec::new(),
            redo: Vec::new(),
            drag_start: None,
        }
    }

    pub fn current(&self) -> &T {
        &self.current
    }

    /// Changes it to `next`: one step to undo (none if nothing changed).
    pub fn change(&mut self, next: T) {
        self.end_drag();
        if next != self.current {
            self.undo.push(std::mem::replace(&mut self.current, next));
            self.redo.clear();
        }
    }

    /// Starts a drag: its steps ([`Edits::drag`]) are one change.
    pub fn begin_drag(&mut self) {
        self.end_drag();
        self.drag_start = Some(self.current.clone());
    }

    /// One step of the drag in progress (or a change of its own, if none is).
    pub fn drag(&mut self, next: T) {
        if self.drag_start.is_some() {
            self.current = next;
        } else {
            self.change(next);
        }
    }

    /// Ends the drag in progress, keeping it as one step to undo if it moved anything.
    pub fn end_drag(&mut self) {
        if let Some(start) = self.drag_start.take()
            && start != self.current
        {
            self.undo.push(start);
            self.redo.clear();
        }
    }

    pub fn is_dragging(&self) -> bool {
        self.drag_start.is_some()
    }

    /// Puts `next` in place of what it now is, as the same step: what the last change came
    /// to once it was carried out (the editor's pairs carried to a new pose's outline).
    pub fn amend(&mut self, next: T) {
        self.current = next;
    }

    /// Takes the last change back as if it was never made (one that could not be carried
    /// out); false if there is none.
    pub fn retract(&mut self) -> bool {
        self.end_drag();
        match self.undo.pop() {
            Some(previous) => {
                self.current = previous;
                true
            }
            None => false,
        }
    }

    /// Goes back one change (ending a drag first); false if there is none.
    pub fn undo(&mut self) -> bool {
        self.end_drag();
        let Some(previous) = self.undo.pop() else {
            return false;
        };
        self.redo
            .push(std::mem::replace(&mut self.current, previous));
        true
    }

    /// Makes the last change undone again; false if there is none.
    pub fn redo(&mut self) -> bool {
        self.end_drag();
        let Some(next) = self.redo.pop() else {
            return false;
        };
        self.undo.push(std::mem::replace(&mut self.current, next));
        true
    }

    pub fn can_undo(&self) -> bool {
        !self.undo.is_empty() || self.drag_start.as_ref().is_some_and(|s| *s != self.current)
    }

    pub fn can_redo(&self) -> bool {
        !self.redo.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::core::Correspondence;
    use bevy::math::Vec2;

    fn set(xs: &[f32]) -> Vec<Correspondence> {
        xs.iter()
            .enumerate()
            .map(|(i, &x)| Correspondence::vertex(i as u32, Vec2::new(x, 0.0)))
            .collect()
    }

    #[test]
    fn undo_after_a_delete_restores_the_correspondence_and_redo_deletes_it_again() {
        let mut edits = Edits::new(set(&[1.0, 2.0, 3.0, 4.0]));
        let mut fewer = edits.current().clone();
        fewer.remove(1);
        edits.change(fewer.clone());
        assert_eq!(edits.current(), &fewer);
        assert!(edits.undo());
        assert_eq!(edits.current(), &set(&[1.0, 2.0, 3.0, 4.0]));
        assert!(edits.redo());
        assert_eq!(edits.current(), &fewer);
        assert!(!edits.redo());
    }

    #[test]
    fn a_change_retracted_is_neither_undone_nor_redone() {
        let mut edits = Edits::new(set(&[1.0, 2.0, 3.0]));
        edits.change(set(&[1.0, 2.5, 3.0]));
        edits.change(set(&[1.0, 2.5, 3.5]));
        assert!(edits.retract());
        assert_eq!(edits.current(), &set(&[1.0, 2.5, 3.0]));
        assert!(!edits.can_redo());
        assert!(edits.undo());
        assert_eq!(edits.current(), &set(&[1.0, 2.0, 3.0]));
    }

    #[test]
    fn a_drag_of_many_steps_is_one_change_and_a_drag_that_moved_nothing_is_none() {
        let mut edits = Edits::new(set(&[1.0, 2.0, 3.0]));
        edits.begin_drag();
        for x in [1.5, 1.8, 1.9] {
            edits.drag(set(&[x, 2.0, 3.0]));
        }
        assert!(edits.can_undo());
        edits.end_drag();
        assert_eq!(edits.current(), &set(&[1.9, 2.0, 3.0]));
        assert!(edits.undo());
        assert_eq!(edits.current(), &set(&[1.0, 2.0, 3.0]));
        assert!(!edits.undo(), "the whole drag was one step");

        edits.begin_drag();
        edits.end_drag();
        assert!(!edits.can_undo());
    }

    #[test]
    fn a_new_change_clears_what_was_undone() {
        let mut edits = Edits::new(set(&[1.0, 2.0, 3.0]));
        edits.change(set(&[1.0, 2.5, 3.0]));
        assert!(edits.undo());
        edits.change(set(&[1.0, 2.0, 3.5]));
        assert!(!edits.can_redo());
        assert!(edits.undo());
        assert_eq!(edits.current(), &set(&[1.0, 2.0, 3.0]));
    }
}
