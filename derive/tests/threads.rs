//! Two derivations started together from two threads both succeed, with identical results:
//! the CAS worker queues them instead of letting Symbolica abort the process.

mod common;

#[test]
fn two_threads_queue_and_agree() {
    let model = common::load("unicycle");
    let (a, b) = std::thread::scope(|s| {
        let a = s.spawn(|| unicycle_derive::derive(&model));
        let b = s.spawn(|| unicycle_derive::derive(&model));
        (a.join().unwrap(), b.join().unwrap())
    });
    let (a, b) = (a.unwrap(), b.unwrap());
    assert_eq!(a.lagrange.canonical(), b.lagrange.canonical());
    assert_eq!(a.energy, b.energy);
}
