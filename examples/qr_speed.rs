use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::qr::{col_pivoting, no_pivoting};
use faer::{Mat, Par};
use std::time::Instant;
fn main() {
    let (m, n) = (600, 30);
    let a = Mat::<f64>::from_fn(m, n, |i, j| ((i * 31 + j * 17) as f64 * 0.37).sin());
    for bs in [1usize, 4, 8, 16, 30, 32] {
        let req =
            no_pivoting::factor::qr_in_place_scratch::<f64>(m, n, bs, Par::Seq, Default::default());
        let mut buf = MemBuffer::new(req);
        let t = Instant::now();
        for _ in 0..2000 {
            let mut qr = a.clone();
            let mut h = Mat::<f64>::zeros(bs, n);
            no_pivoting::factor::qr_in_place(
                qr.as_mut(),
                h.as_mut(),
                Par::Seq,
                MemStack::new(&mut buf),
                Default::default(),
            );
        }
        println!(
            "nopiv bs {bs}: {:.1} us",
            t.elapsed().as_secs_f64() * 1e6 / 2000.0
        );
    }
    let bs = 1;
    let req = col_pivoting::factor::qr_in_place_scratch::<usize, f64>(
        m,
        n,
        bs,
        Par::Seq,
        Default::default(),
    );
    let mut buf = MemBuffer::new(req.or(StackReq::EMPTY));
    let t = Instant::now();
    for _ in 0..2000 {
        let mut qr = a.clone();
        let mut h = Mat::<f64>::zeros(bs, n);
        let mut p = vec![0usize; n];
        let mut pi = vec![0usize; n];
        col_pivoting::factor::qr_in_place(
            qr.as_mut(),
            h.as_mut(),
            &mut p,
            &mut pi,
            Par::Seq,
            MemStack::new(&mut buf),
            Default::default(),
        );
    }
    println!("piv: {:.1} us", t.elapsed().as_secs_f64() * 1e6 / 2000.0);
    let t = Instant::now();
    for _ in 0..2000 {
        let _ = std::hint::black_box(a.clone());
    }
    println!("clone: {:.1} us", t.elapsed().as_secs_f64() * 1e6 / 2000.0);
    println!(
        "recommended bs {}",
        no_pivoting::factor::recommended_block_size::<f64>(m, n)
    );
}
