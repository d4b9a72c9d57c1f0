//! A run that fails halfway keeps every output row written before the failure, and the error
//! names the time and the subsystem.

use fwt_core::{
    PortKind, PortSpec, PortValues, PortValuesMut, StateView, Subsystem, SubsystemError,
};
use fwt_sim::output::{
    OpenFastOutWriter, OpenFastOutbWriter, OutHeader, read_openfast_out, read_openfast_outb,
};
use fwt_sim::runner::drive;
use fwt_sim::testkit::LinearSecondOrder;
use fwt_sim::{AssemblyBuilder, IntegratorSettings};
use nalgebra::DMatrix;

/// A force source that fails once the time passes `fail_after`.
struct FailingForce {
    fail_after: f64,
    outputs: Vec<PortSpec>,
}

impl Subsystem for FailingForce {
    fn name(&self) -> &str {
        "failing"
    }
    fn input_ports(&self) -> &[PortSpec] {
        &[]
    }
    fn output_ports(&self) -> &[PortSpec] {
        &self.outputs
    }
    fn outputs(
        &mut self,
        s: &StateView,
        _u: PortValues,
        mut y: PortValuesMut,
    ) -> Result<(), SubsystemError> {
        if s.t > self.fail_after {
            return Err(SubsystemError::Failed("table ended".into()));
        }
        y.port(0)[0] = 1.0;
        Ok(())
    }
}

/// An oscillator driven by a force that fails after t = 0.5 s, stepped at 0.01 s.
fn failing_assembly() -> fwt_sim::Coordinator {
    let osc = LinearSecondOrder::new(
        "osc",
        DMatrix::from_element(1, 1, 1.0),
        DMatrix::zeros(1, 1),
        DMatrix::from_element(1, 1, 4.0),
        vec![0.0],
        vec![0.0],
        true,
    );
    let mut b = AssemblyBuilder::new();
    b.add(Box::new(osc));
    b.add(Box::new(FailingForce {
        fail_after: 0.5,
        outputs: vec![PortSpec::new("force", PortKind::Vector(1), "N")],
    }));
    b.connect("failing.force", "osc.force");
    b.build(
        IntegratorSettings {
            dt: 0.01,
            ..Default::default()
        },
        0.0,
    )
    .unwrap()
}

#[test]
fn results_before_a_failure_are_kept_and_the_error_names_the_time() {
    let mut co = failing_assembly();
    let dir = std::env::temp_dir().join(format!("fwt-failing-run-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("failing.out");
    let mut sink = OpenFastOutWriter::create(&path, OutHeader::new("failing run")).unwrap();
    let err = drive(&mut co, &mut sink, 100, 5, false).unwrap_err();
    let message = format!("{err:#}");
    println!("{message}");
    assert!(
        message.contains("t = 0.5100 s")
            && message.contains("failing")
            && message.contains("table ended"),
        "{message}"
    );
    assert!(message.contains("after t = 0.5000 s"), "{message}");
    // Rows at 0, 0.05, ..., 0.5 are on disk.
    let kept = read_openfast_out(&path).unwrap();
    assert_eq!(kept.channel("Time").unwrap().len(), 11);
    assert!((kept.channel("Time").unwrap()[10] - 0.5).abs() < 1e-9);
    std::fs::remove_dir_all(&dir).ok();
}

/// The binary output is built from its row file when the failing run finishes the sink, so it
/// holds the same rows as the text output.
#[test]
fn the_outb_of_a_failing_run_holds_every_row_before_the_failure() {
    let mut co = failing_assembly();
    let dir = std::env::temp_dir().join(format!("fwt-failing-outb-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("failing.outb");
    let mut sink = OpenFastOutbWriter::create(&path, OutHeader::new("failing run")).unwrap();
    let err = drive(&mut co, &mut sink, 100, 5, false).unwrap_err();
    assert!(format!("{err:#}").contains("table ended"), "{err:#}");
    let kept = read_openfast_outb(&path).unwrap();
    assert_eq!(kept.time().len(), 11);
    assert!((kept.time()[10] - 0.5).abs() < 1e-12);
    assert!(!sink.part_path().exists());
    std::fs::remove_dir_all(&dir).ok();
}
