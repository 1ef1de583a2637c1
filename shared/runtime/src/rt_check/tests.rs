use super::*;

/// The chair's PC as it should be: PREEMPT_RT, limits raised, CPU 1 isolated.
fn chair_pc() -> MachineFacts {
    MachineFacts {
        kernel_release: "6.1.0-28-rt-amd64".into(),
        kernel_version: "#1 SMP PREEMPT_RT Debian 6.1.119-1".into(),
        realtime: true,
        preempt_mode: None,
        cmdline: "isolcpus=1 nohz_full=1 rcu_nocbs=1".into(),
        rt_runtime_us: Some(950_000),
        rt_period_us: Some(1_000_000),
        memlock_bytes: None,
        rtprio_limit: 95,
        privileged: false,
        governors: vec![(0, "performance".into()), (1, "performance".into())],
        online_cpus: vec![0, 1],
        isolated_cpus: vec![1],
    }
}

/// A stock laptop: a PREEMPT_DYNAMIC kernel left voluntary, the default limits, ondemand.
fn laptop() -> MachineFacts {
    MachineFacts {
        kernel_release: "6.1.0-28-amd64".into(),
        kernel_version: "#1 SMP PREEMPT_DYNAMIC Debian 6.1.119-1".into(),
        realtime: false,
        cmdline: "quiet".into(),
        memlock_bytes: Some(8 << 20),
        rtprio_limit: 0,
        governors: vec![(0, "ondemand".into()), (1, "performance".into())],
        isolated_cpus: vec![],
        ..chair_pc()
    }
}

/// What rolland3.toml asks: FIFO up to 90, locked memory, critical processes on CPUs 0 and 1.
fn rolland3() -> Needs {
    Needs {
        max_fifo_priority: Some(90),
        lock_memory: true,
        pinned: [0, 1].into(),
        critical_cpus: [0, 1].into(),
        strict: true,
    }
}

fn verdicts(rows: &[CheckRow]) -> Vec<(&'static str, Verdict)> {
    rows.iter().map(|r| (r.item, r.verdict)).collect()
}

#[test]
fn the_chair_pc_as_it_should_be_passes_every_check() {
    let rows = evaluate(&chair_pc(), &rolland3());
    assert!(
        rows.iter().all(|r| r.verdict == Verdict::Ok),
        "{}",
        table(&rows)
    );
    assert!(rows.iter().all(|r| r.change.is_empty()));
}

#[test]
fn a_stock_laptop_is_told_what_to_change_for_each_shortfall() {
    use Verdict::*;
    let rows = evaluate(&laptop(), &rolland3());
    assert_eq!(
        verdicts(&rows),
        [
            ("kernel preemption", Improve),
            ("RT throttling", Ok),
            ("memlock limit", Refused),
            ("FIFO priorities allowed", Refused),
            ("CPU governor", Improve),
            ("isolated CPUs", Improve),
        ],
        "{}",
        table(&rows)
    );
    let change = |item: &str| {
        rows.iter()
            .find(|r| r.item == item)
            .map(|r| r.change.clone())
    };
    assert!(change("kernel preemption").is_some_and(|c| c.contains("linux-image-rt")));
    assert!(change("memlock limit").is_some_and(|c| c.contains("LimitMEMLOCK=infinity")));
    assert!(change("FIFO priorities allowed").is_some_and(|c| c.contains("up to 90")));
    assert!(rows[4].found.contains("cpu0 ondemand") && !rows[4].found.contains("cpu1"));
    assert!(change("isolated CPUs").is_some_and(|c| c.contains("isolcpus=1 ")));
}

#[test]
fn root_is_not_limited_and_a_deployment_without_fifo_needs_nothing() {
    let root = MachineFacts {
        privileged: true,
        ..laptop()
    };
    let rows = evaluate(&root, &rolland3());
    let v = verdicts(&rows);
    assert_eq!(v[2], ("memlock limit", Verdict::Ok));
    assert_eq!(v[3], ("FIFO priorities allowed", Verdict::Ok));
    let sim = Needs::default();
    let rows = evaluate(&laptop(), &sim);
    assert!(
        rows[2..4].iter().all(|r| r.verdict == Verdict::Ok),
        "{}",
        table(&rows)
    );
}

#[test]
fn a_cpu_the_machine_has_not_is_refused_and_throttling_off_is_named() {
    let one_cpu = MachineFacts {
        online_cpus: vec![0],
        rt_runtime_us: Some(-1),
        ..chair_pc()
    };
    let rows = evaluate(&one_cpu, &rolland3());
    assert_eq!(rows[5].verdict, Verdict::Refused, "{}", table(&rows));
    assert!(rows[5].change.contains("CPU 1"), "{}", rows[5].change);
    assert_eq!(rows[1].verdict, Verdict::Improve);
    assert!(rows[1].change.contains("950000"));
    let unthrottled = MachineFacts {
        rt_runtime_us: Some(1_000_000),
        ..chair_pc()
    };
    assert_eq!(throttling(&unthrottled).verdict, Verdict::Improve);
}

#[test]
fn preemption_models_are_told_apart() {
    let model = |version: &str, cmdline: &str| {
        let m = MachineFacts {
            kernel_version: version.into(),
            realtime: false,
            cmdline: cmdline.into(),
            ..chair_pc()
        };
        preemption(&m)
    };
    assert_eq!(model("#1 SMP PREEMPT_RT", "").verdict, Verdict::Ok);
    assert!(model("#1 SMP PREEMPT_DYNAMIC", "preempt=full")
        .found
        .starts_with("full"));
    assert!(model("#1 SMP PREEMPT_DYNAMIC", "")
        .found
        .contains("voluntary"));
    assert!(model("#1 SMP", "").found.starts_with("voluntary or none"));
    assert_ne!(model("#1 SMP", "").verdict, Verdict::Ok);
}

#[test]
fn cpu_lists_parse_as_the_kernel_writes_them() {
    assert_eq!(parse_cpu_list("0-3,5\n"), [0, 1, 2, 3, 5]);
    assert_eq!(parse_cpu_list(""), Vec::<usize>::new());
    assert_eq!(parse_cpu_list("7"), [7]);
    assert_eq!(parse_cpu_list("3-1,x,2"), [2]);
}

#[test]
fn the_needs_of_the_chairs_deployment_are_read_from_it() {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../rt_config/rolland3.toml");
    let d = Deployment::load(&path).expect("rolland3.toml loads");
    let n = Needs::of(&d);
    assert_eq!(n.max_fifo_priority, Some(90));
    assert!(n.lock_memory && n.strict);
    assert!(n.critical_cpus.contains(&1), "{n:?}");
}
