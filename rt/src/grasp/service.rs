//! The grasp thread: it subscribes to `PREFIX/grasp` and `PREFIX/friction`, builds what they
//! bring and hands it to the cycle, which hands the old grasp back to be freed there.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, SyncSender, TryRecvError, TrySendError, sync_channel};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use slipguard::grasp::GsfsOptions;
use slipguard::online::{GraspSwap, GuardModel};

use super::check::{GraspFault, build_swap, lowered};
use crate::ipc::{self, IpcError};
use crate::messages::{FrictionEstimate, Grasp};

/// How often the builder thread looks for a new grasp message.
const POLL: Duration = Duration::from_millis(1);

/// A grasp built by the [`GraspService`] thread, for the cycle.
#[derive(Debug)]
pub enum Built {
    /// Ready to be swapped in.
    Swap {
        /// The new grasp (after the swap: the old one, to be handed back; boxed so that
        /// it is freed where it was allocated, on the grasp thread).
        swap: Box<GraspSwap>,
        /// The message's `seq`.
        seq: u64,
        /// How long checking and building it took (ns).
        build_ns: u64,
        /// Whether it is the grasp in force with a friction estimate applied (else a new
        /// [`Grasp`]).
        friction: bool,
    },
    /// Refused: the grasp in force stays.
    Refused {
        /// The message's `revision` (a friction estimate: the grasp in force's).
        revision: u64,
        /// The message's `seq`.
        seq: u64,
        /// Why.
        fault: GraspFault,
        /// Whether it was a friction estimate.
        friction: bool,
    },
}

/// The thread that subscribes to `PREFIX/grasp` and `PREFIX/friction`, builds each new grasp
/// (or the grasp in force with a friction estimate applied) and hands it to the cycle: one
/// grasp in flight at a time (the next message is read once the cycle has handed the last swap
/// back), the newest message superseding any older one not yet read.
pub struct GraspService {
    ready: Receiver<Built>,
    back: SyncSender<Box<GraspSwap>>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

/// What the grasp thread keeps between messages.
struct Builder {
    running: Arc<GuardModel>,
    opts: GsfsOptions,
    /// The revision in force.
    in_force: u64,
    /// The grasp in force as a message (`None`: the grasp file has more contacts than a
    /// message carries), for the friction estimates to lower.
    current: Option<Grasp>,
}

impl Builder {
    /// A new [`Grasp`]: `None` when it is the grasp in force sent again.
    fn grasp(&mut self, msg: &Grasp) -> Option<Built> {
        if msg.revision == self.in_force && self.in_force > 0 {
            return None;
        }
        let start = Instant::now();
        let result = if msg.revision == 0 || msg.revision < self.in_force {
            Err(GraspFault::Revision {
                found: msg.revision,
                in_force: self.in_force,
            })
        } else {
            build_swap(msg, &self.running, &self.opts)
        };
        if result.is_ok() {
            self.in_force = msg.revision;
            self.current = Some(*msg);
        }
        Some(built(result, msg.revision, msg.seq, start, false))
    }

    /// A friction estimate: `None` when it lowers nothing.
    fn friction(&mut self, est: &FrictionEstimate) -> Option<Built> {
        let start = Instant::now();
        let result = match &self.current {
            None => Err(GraspFault::NoBase),
            Some(c) => lowered(c, est, self.in_force),
        };
        let result = match result {
            Ok(None) => return None,
            Ok(Some(m)) => {
                build_swap(&m, &self.running, &self.opts).inspect(|_| self.current = Some(m))
            }
            Err(e) => Err(e),
        };
        Some(built(result, self.in_force, est.seq, start, true))
    }
}

/// The [`Built`] of a build that started at `start`.
fn built(
    result: Result<GraspSwap, GraspFault>,
    revision: u64,
    seq: u64,
    start: Instant,
    friction: bool,
) -> Built {
    let build_ns = u64::try_from(start.elapsed().as_nanos()).unwrap_or(u64::MAX);
    match result {
        Ok(swap) => Built::Swap {
            swap: Box::new(swap),
            seq,
            build_ns,
            friction,
        },
        Err(fault) => Built::Refused {
            revision,
            seq,
            fault,
            friction,
        },
    }
}

impl GraspService {
    /// Starts the thread for the guard whose model is `running` (the chain and settings
    /// every grasp keeps), building GSFS with `opts`, on the services under `prefix`;
    /// `initial` is the grasp file's grasp as a message (revision 0), which friction
    /// estimates lower until a [`Grasp`] replaces it (`None`: estimates are refused until
    /// then). Returns once its subscribers are open.
    pub fn spawn(
        prefix: &str,
        running: Arc<GuardModel>,
        opts: GsfsOptions,
        initial: Option<Grasp>,
    ) -> Result<Self, IpcError> {
        let (ready_tx, ready) = sync_channel::<Built>(1);
        let (back, back_rx) = sync_channel::<Box<GraspSwap>>(1);
        let (open_tx, open_rx) = sync_channel::<Result<(), IpcError>>(1);
        let stop = Arc::new(AtomicBool::new(false));
        let stopped = stop.clone();
        let prefix = prefix.to_owned();
        let mut builder = Builder {
            running,
            opts,
            in_force: 0,
            current: initial,
        };
        let thread = std::thread::Builder::new()
            .name("slipguard-grasp".into())
            .spawn(move || {
                let ports = ipc::node("slipguard-grasp").and_then(|node| {
                    let grasps = ipc::subscriber::<Grasp>(&node, &prefix, "grasp")?;
                    let estimates =
                        ipc::subscriber::<FrictionEstimate>(&node, &prefix, "friction")?;
                    Ok((node, grasps, estimates))
                });
                let (_node, grasps, estimates) = match ports {
                    Ok(p) => {
                        let _ = open_tx.send(Ok(()));
                        p
                    }
                    Err(e) => {
                        let _ = open_tx.send(Err(e));
                        return;
                    }
                };
                let mut in_flight = false;
                let mut pending: Option<Built> = None;
                while !stopped.load(Ordering::Relaxed) {
                    loop {
                        match back_rx.try_recv() {
                            // The old model is dropped here, off the cycle.
                            Ok(old) => {
                                drop(old);
                                in_flight = false;
                            }
                            Err(TryRecvError::Empty) => break,
                            Err(TryRecvError::Disconnected) => return,
                        }
                    }
                    if !in_flight && pending.is_none() {
                        // A new grasp first: an estimate is about the grasp in force.
                        let out = match ipc::newest(&grasps) {
                            Some(s) => {
                                let msg = *s.payload();
                                drop(s);
                                builder.grasp(&msg)
                            }
                            None => ipc::newest(&estimates).and_then(|s| {
                                let est = *s.payload();
                                drop(s);
                                builder.friction(&est)
                            }),
                        };
                        if let Some(b) = out {
                            in_flight = matches!(b, Built::Swap { .. });
                            pending = Some(b);
                        }
                    }
                    // What the cycle has not taken yet waits here, not in a blocking send, so
                    // that the thread sees the stop flag whatever the cycle does.
                    if let Some(b) = pending.take() {
                        match ready_tx.try_send(b) {
                            Ok(()) => {}
                            Err(TrySendError::Full(b)) => pending = Some(b),
                            Err(TrySendError::Disconnected(_)) => return,
                        }
                    }
                    std::thread::sleep(POLL);
                }
            })
            .map_err(|e| IpcError::Thread(e.to_string()))?;
        match open_rx.recv() {
            Ok(Ok(())) => Ok(Self {
                ready,
                back,
                stop,
                thread: Some(thread),
            }),
            Ok(Err(e)) => Err(e),
            Err(_) => Err(IpcError::Thread("the grasp thread ended at start".into())),
        }
    }

    /// A grasp the thread has built or refused, if any (the cycle's call: never waits,
    /// allocates nothing).
    pub fn poll(&self) -> Option<Built> {
        self.ready.try_recv().ok()
    }

    /// Hands a swap back (holding the model the guard gave up) to be dropped off the cycle.
    /// Never waits: one swap is in flight at a time, so the slot is free; should it not be,
    /// the swap is dropped here.
    pub fn give_back(&self, swap: Box<GraspSwap>) {
        let _ = self.back.try_send(swap);
    }
}

impl Drop for GraspService {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}
