//! Encode and decode timings of the two datagrams on the 100 Hz path: `InputSample` in,
//! `JointTargets` out.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rhythm_wire::{InputSample, JointTargets, MAX_DATAGRAM, Message};

fn sample() -> InputSample {
    InputSample::new(1, 42, 1_234_567_890, &[0.25, -0.5, 1.0, 2.0]).expect("valid sample")
}

fn targets() -> JointTargets {
    JointTargets {
        sequence: 42,
        time_ns: 1_234_567_890,
        positions: [0.1, -0.2, 0.3, -0.4, 0.5, -0.6, 0.7, -0.8],
        velocities: Some([1.0; 8]),
    }
}

fn bench<M: Message + Copy>(c: &mut Criterion, name: &str, msg: M) {
    let mut buf = [0u8; MAX_DATAGRAM];
    c.bench_function(&format!("{name}/encode"), |b| {
        b.iter(|| black_box(black_box(msg).encode(&mut buf)))
    });
    let len = msg.encode(&mut buf).expect("encodes");
    let bytes = &buf[..len];
    c.bench_function(&format!("{name}/decode"), |b| {
        b.iter(|| black_box(M::decode(black_box(bytes))))
    });
}

fn codec(c: &mut Criterion) {
    bench(c, "input_sample", sample());
    bench(c, "joint_targets", targets());
}

criterion_group!(benches, codec);
criterion_main!(benches);
