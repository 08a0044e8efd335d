//! What iceoryx2 0.10 allocates in the calls a guard cycle makes, measured with a counting
//! allocator (this thread only): `receive()` on a connected subscriber, and a publisher's
//! `loan_uninit()` + `send()` (through `ipc::publish`). The numbers are printed and written
//! in `docs/online.md`; the test fails if receiving starts to allocate or if publishing allocates
//! more than once per sample.

mod counting;

use counting::counted;
use slipguard_rt::ipc;
use slipguard_rt::messages::{Corrected, Lookahead, Status, VERSION};

#[test]
fn iceoryx2_allocations_in_the_cycle_calls() {
    let prefix = format!("slipguard_alloc_{}", std::process::id());
    let node = ipc::node("slipguard-alloc-test").unwrap();
    let la_pub = ipc::publisher::<Lookahead>(&node, &prefix, "lookahead").unwrap();
    let la_sub = ipc::subscriber::<Lookahead>(&node, &prefix, "lookahead").unwrap();
    let c_pub = ipc::publisher::<Corrected>(&node, &prefix, "corrected").unwrap();
    let c_sub = ipc::subscriber::<Corrected>(&node, &prefix, "corrected").unwrap();
    let s_pub = ipc::publisher::<Status>(&node, &prefix, "status").unwrap();
    let s_sub = ipc::subscriber::<Status>(&node, &prefix, "status").unwrap();
    // Connect (the first send and receive set up the connections).
    for _ in 0..3 {
        ipc::publish(&la_pub, |m: &mut Lookahead| m.version = VERSION).unwrap();
        ipc::publish(&c_pub, |m: &mut Corrected| m.version = VERSION).unwrap();
        ipc::publish(&s_pub, |m: &mut Status| m.version = VERSION).unwrap();
        assert!(ipc::newest(&la_sub).is_some());
        assert!(ipc::newest(&c_sub).is_some());
        assert!(ipc::newest(&s_sub).is_some());
    }
    const N: usize = 1000;
    let mut publish = (0, 0);
    let mut receive = (0, 0);
    let mut empty = (0, 0);
    for i in 0..N {
        let (_, a, b) = counted(|| {
            ipc::publish(&la_pub, |m: &mut Lookahead| m.seq = i as u64).unwrap();
            ipc::publish(&c_pub, |m: &mut Corrected| m.seq = i as u64).unwrap();
            ipc::publish(&s_pub, |m: &mut Status| m.seq = i as u64).unwrap();
        });
        publish = (publish.0 + a, publish.1 + b);
        let (got, a, b) = counted(|| {
            let la = ipc::newest(&la_sub).map(|s| s.payload().seq);
            let c = ipc::newest(&c_sub).map(|s| s.payload().seq);
            let s = ipc::newest(&s_sub).map(|s| s.payload().seq);
            (la, c, s)
        });
        assert_eq!(got, (Some(i as u64), Some(i as u64), Some(i as u64)));
        receive = (receive.0 + a, receive.1 + b);
        let (none, a, b) = counted(|| ipc::newest(&la_sub).is_none());
        assert!(none);
        empty = (empty.0 + a, empty.1 + b);
    }
    let per =
        |x: (usize, usize), k: usize| (x.0 as f64 / (N * k) as f64, x.1 as f64 / (N * k) as f64);
    println!(
        "iceoryx2 per sample: publish (loan_uninit + send) {:?} allocations/bytes, receive {:?}, empty receive {:?}",
        per(publish, 3),
        per(receive, 3),
        per(empty, 1)
    );
    assert_eq!(receive.0, 0, "receive allocated {} bytes", receive.1);
    assert_eq!(empty.0, 0);
    assert!(
        publish.0 <= 3 * N,
        "{} allocations for {} samples",
        publish.0,
        3 * N
    );
}
