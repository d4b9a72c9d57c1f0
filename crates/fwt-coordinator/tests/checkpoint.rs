//! Checkpoint and resume of an assembly: the resumed steps equal the uninterrupted ones bit for
//! bit, a checkpoint of another assembly is refused with the difference named, and a subsystem
//! that does not say what its state is cannot be checkpointed.

use fwt_coordinator::testkit::{LinearFirstOrder, LinearSecondOrder};
use fwt_coordinator::{AssemblyBuilder, Coordinator, IntegratorSettings, StepError};
use fwt_core::{PortSpec, PortValues, PortValuesMut, StateView, Subsystem, SubsystemError};
use nalgebra::DMatrix;

fn m(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
    DMatrix::from_row_slice(rows, cols, v)
}

/// An oscillator in a feedback loop with a first-order filter (second- and first-order
/// unknowns, BDF2 history, predictor history): the state a checkpoint must carry.
fn loop_assembly(dt: f64, filter_name: &str) -> Coordinator {
    let osc = LinearSecondOrder::new(
        "osc",
        m(1, 1, &[2.0]),
        m(1, 1, &[0.1]),
        m(1, 1, &[50.0]),
        vec![1.0],
        vec![0.0],
        true,
    );
    let filter = LinearFirstOrder::new(
        filter_name,
        m(1, 1, &[-4.0]),
        m(1, 1, &[4.0]),
        m(1, 1, &[-30.0]),
        m(1, 1, &[0.0]),
        vec![0.0],
        "m",
        "N",
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(osc));
    b.add(Box::new(filter));
    b.connect("osc.position", &format!("{filter_name}.u"));
    b.connect(&format!("{filter_name}.y"), "osc.force");
    b.build(
        IntegratorSettings {
            dt,
            ..Default::default()
        },
        0.0,
    )
    .unwrap()
}

/// The bits of time, coordinates, rates, accelerations and states.
fn bits(co: &Coordinator) -> Vec<u64> {
    let (q, qd, qdd) = co.coordinates();
    std::iter::once(co.time())
        .chain(q.iter().chain(qd).chain(qdd).chain(co.states()).copied())
        .map(f64::to_bits)
        .collect()
}

#[test]
fn a_resumed_assembly_repeats_the_uninterrupted_steps_bit_for_bit() {
    let mut whole = loop_assembly(0.01, "filter");
    whole.initialize().unwrap();
    let mut reference = Vec::new();
    for _ in 0..300 {
        whole.step().unwrap();
        reference.push(bits(&whole));
    }

    let mut first = loop_assembly(0.01, "filter");
    first.initialize().unwrap();
    for _ in 0..137 {
        first.step().unwrap();
    }
    let bytes = first.checkpoint().unwrap();

    let mut resumed = loop_assembly(0.01, "filter");
    resumed.restore(&bytes).unwrap();
    assert_eq!(resumed.steps_taken(), 137);
    for (n, expected) in reference.iter().enumerate().skip(137) {
        resumed.step().unwrap();
        assert_eq!(&bits(&resumed), expected, "step {}", n + 1);
    }
    assert_eq!(resumed.stats().steps, whole.stats().steps);
    assert_eq!(
        resumed.stats().newton_iterations,
        whole.stats().newton_iterations
    );
}

#[test]
fn a_checkpoint_of_another_assembly_is_refused_with_the_difference() {
    let mut co = loop_assembly(0.01, "filter");
    co.initialize().unwrap();
    co.step().unwrap();
    let bytes = co.checkpoint().unwrap();

    let err = loop_assembly(0.02, "filter").restore(&bytes).unwrap_err();
    assert!(matches!(err, StepError::Checkpoint(_)), "{err}");
    assert!(err.to_string().contains("dt = 0.01 s"), "{err}");

    let err = loop_assembly(0.01, "lowpass").restore(&bytes).unwrap_err();
    assert!(err.to_string().contains("\"lowpass\""), "{err}");

    let err = loop_assembly(0.01, "filter")
        .restore(b"not a checkpoint")
        .unwrap_err();
    assert!(err.to_string().contains("FWTCHK04"), "{err}");

    // A checkpoint of the earlier format is refused by name, not decoded.
    let mut older = bytes.clone();
    older[..8].copy_from_slice(b"FWTCHK03");
    let err = loop_assembly(0.01, "filter").restore(&older).unwrap_err();
    assert!(
        err.to_string()
            .contains("format FWTCHK03 and this build reads FWTCHK04"),
        "{err}"
    );

    let mut truncated = bytes.clone();
    truncated.truncate(bytes.len() / 2);
    let err = loop_assembly(0.01, "filter")
        .restore(&truncated)
        .unwrap_err();
    assert!(err.to_string().contains("damaged"), "{err}");

    // One flipped bit in a saved number would resume another run: the checksum refuses it.
    let mut flipped = bytes.clone();
    let last = flipped.len() - 20;
    flipped[last] ^= 1;
    let err = loop_assembly(0.01, "filter").restore(&flipped).unwrap_err();
    assert!(err.to_string().contains("checksum"), "{err}");
}

/// A subsystem that keeps the defaults of `save_state`/`restore_state`.
struct Silent {
    outputs: Vec<PortSpec>,
}

impl Subsystem for Silent {
    fn name(&self) -> &str {
        "silent"
    }
    fn input_ports(&self) -> &[PortSpec] {
        &[]
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn outputs(
        &mut self,
        _state: &StateView,
        _inputs: PortValues,
        _outputs: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        Ok(())
    }
}

#[test]
fn a_subsystem_that_does_not_say_its_state_cannot_be_checkpointed() {
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(LinearSecondOrder::new(
        "osc",
        m(1, 1, &[1.0]),
        m(1, 1, &[0.0]),
        m(1, 1, &[1.0]),
        vec![1.0],
        vec![0.0],
        false,
    )));
    b.add(Box::new(Silent {
        outputs: Vec::new(),
    }));
    let mut co = b
        .build(
            IntegratorSettings {
                dt: 0.01,
                ..Default::default()
            },
            0.0,
        )
        .unwrap();
    assert!(matches!(co.checkpoint(), Err(StepError::Checkpoint(_))));
    co.initialize().unwrap();
    let err = co.checkpoint().unwrap_err().to_string();
    assert!(
        err.contains("`silent` cannot be checkpointed") && err.contains("save_state"),
        "{err}"
    );
}
