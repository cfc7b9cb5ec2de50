//! The element passes: loops over every element of every kind with its coordinate and its
//! local view, over those with event functions, over those that transmit something on their
//! regime, and over those with a damper. The macros
//! expand where `each_kind!` is in scope (`assembly/mod.rs`).

/// Applies `$body` to every element `$e` of every kind with its coordinate `$c` and its local
/// context `$local` at `$at`.
macro_rules! each_element {
    ($self:expr, $at:expr, $u:expr, $v:expr, |$e:ident, $c:ident, $local:ident| $body:expr) => {
        each_kind!($self.elements, |set| {
            for ($e, ranges) in set.items.iter().zip(&set.ranges) {
                let $c = $e.coordinate();
                let $local = set.local_of($e, ranges, $at, $u, $v);
                $body
            }
        })
    };
}

/// Like `each_element!`, over the elements that have event functions, with `$r` the range of
/// theirs in the system's.
macro_rules! each_event_element {
    ($self:expr, $at:expr, $u:expr, $v:expr, |$e:ident, $c:ident, $local:ident, $r:ident| $body:expr) => {
        each_kind!($self.elements, |set| {
            if set.has_events {
                for ($e, ranges) in set.items.iter().zip(&set.ranges) {
                    let $r = ranges[0].clone();
                    if !$r.is_empty() {
                        let $c = $e.coordinate();
                        let $local = set.local_of($e, ranges, $at, $u, $v);
                        $body
                    }
                }
            }
        })
    };
}

/// Like `each_element!`, over the elements that transmit something on their regime: one idle
/// there ([`crate::elements::Element::idle_at`], a mesh inside its clearance with `alpha = 0`)
/// adds no force and no tangent, and is passed over once its local view is built.
macro_rules! each_active_element {
    ($self:expr, $at:expr, $u:expr, $v:expr, |$e:ident, $c:ident, $local:ident| $body:expr) => {
        each_element!($self, $at, $u, $v, |$e, $c, $local| {
            if !$e.idle_at(&$local) {
                $body
            }
        })
    };
}

/// Like `each_active_element!`, over the elements with a damper
/// ([`crate::elements::Element::undamped`] false): a kind without any is passed over, and an
/// element without one before its local view is built.
macro_rules! each_damped_element {
    ($self:expr, $at:expr, $u:expr, $v:expr, |$e:ident, $c:ident, $local:ident| $body:expr) => {
        each_kind!($self.elements, |set| {
            if set.damped {
                for ($e, ranges) in set.items.iter().zip(&set.ranges) {
                    if !$e.undamped() {
                        let $c = $e.coordinate();
                        let $local = set.local_of($e, ranges, $at, $u, $v);
                        if !$e.idle_at(&$local) {
                            $body
                        }
                    }
                }
            }
        })
    };
}
