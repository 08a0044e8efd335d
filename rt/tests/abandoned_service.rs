//! A process killed while iceoryx2 creates a service leaves the service's static storage in
//! its initial permissions (owner read-write, never finalized), and iceoryx2 0.10 reports
//! every later open of it as `HangsInCreation`, forever: a sidecar restarted after such a
//! kill exited at start-up (found by `faults_during_correction`'s kill/restart rounds). The
//! patched static storage (`vendor/iceoryx2-cal`) removes a storage that is still unfinalized
//! 2 s after its last write, and `ipc::service` retries, so the service is created afresh.
//! Made here without a kill: a live service's static storage is put back into its initial
//! permissions and aged, as an abandoned one is.

use std::os::unix::fs::PermissionsExt;
use std::path::PathBuf;

use slipguard_rt::ipc;
use slipguard_rt::messages::Status;

fn service_files() -> Vec<PathBuf> {
    std::fs::read_dir("/tmp/iceoryx2/services")
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default()
}

#[test]
fn a_service_left_in_creation_is_created_afresh() {
    let prefix = format!("slipguard_abandoned_{}", std::process::id());
    let before = service_files();
    let first = ipc::node("slipguard-abandoned-first").unwrap();
    let _made = ipc::service::<Status>(&first, &prefix, "status").unwrap();
    let made: Vec<PathBuf> = service_files()
        .into_iter()
        .filter(|p| !before.contains(p))
        .collect();
    assert_eq!(
        made.len(),
        1,
        "one static storage for the new service: {made:?}"
    );
    let file = &made[0];
    // Back to the creator's initial permissions, last written 10 s ago: as a creator
    // killed before it finalized the storage leaves it.
    std::fs::set_permissions(file, std::fs::Permissions::from_mode(0o600)).unwrap();
    let old = std::time::SystemTime::now() - std::time::Duration::from_secs(10);
    std::fs::File::options()
        .write(true)
        .open(file)
        .unwrap()
        .set_modified(old)
        .unwrap();
    let t = std::time::Instant::now();
    let second = ipc::node("slipguard-abandoned-second").unwrap();
    let opened = ipc::service::<Status>(&second, &prefix, "status");
    assert!(
        opened.is_ok(),
        "opening a service left in creation: {:?}",
        opened.err()
    );
    println!("opened a service left in creation in {:?}", t.elapsed());
    let publisher = ipc::publisher::<Status>(&second, &prefix, "status");
    assert!(publisher.is_ok(), "{:?}", publisher.err());
}
