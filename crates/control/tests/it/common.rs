//! Set-up of this crate's tests that the shared test-support crate does not have: the
//! contacts the control tests start from.

use rollgrasp_control::ContactEstimate;

/// Contacts on the Figure 6 hand ([`rollgrasp_test_support::hands::figure6`]) away from every
/// antipodal pair, so that a plan from them has somewhere to roll: the start of the laws'
/// tests (the control benchmark starts from the same contacts).
pub const FIGURE6_CONTACTS: ContactEstimate = ContactEstimate {
    u: 1.9,
    u_bar: 0.7,
    s: 3.1,
    s_bar: 8.0,
};
