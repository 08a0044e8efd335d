//! The grasp: the contacts through which the hand holds the object, and (with the grasp
//! spatial force space) the set of wrenches they can apply.

mod contact;

pub use contact::Contact;
