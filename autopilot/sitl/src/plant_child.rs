//! The plant as a child process: started by the SITL, never outliving it.
//!
//! Three layers make sure no plant is left behind: `kill_on_drop` (normal exit and unwinding
//! panics), `PR_SET_PDEATHSIG` = SIGKILL (the autopilot dies hard: abort, SIGKILL, OOM), and an
//! explicit [`PlantChild::shutdown`] on orderly exit, which waits for the child so its exit is
//! reaped and logged. The child gets its own process group, so a Ctrl-C in the terminal reaches
//! only the SITL, which then stops the plant in order (SIGTERM, wait, SIGKILL).

use std::ffi::OsString;
use std::io;
use std::path::PathBuf;
use std::process::{ExitStatus, Stdio};
use std::time::Duration;

use tokio::process::{Child, Command};

pub struct PlantChild {
    child: Child,
    pid: u32,
}

impl PlantChild {
    /// Start `program args...`, stdout/stderr inherited (its `tracing` lines appear with ours).
    pub fn spawn(program: &PathBuf, args: &[OsString]) -> io::Result<Self> {
        let mut cmd = Command::new(program);
        cmd.args(args).stdin(Stdio::null()).kill_on_drop(true);
        // SAFETY: the closure runs in the forked child before exec and only calls
        // async-signal-safe functions (setpgid, prctl, getppid, _exit).
        unsafe {
            let parent = libc::getpid();
            cmd.pre_exec(move || {
                if libc::setpgid(0, 0) != 0 {
                    return Err(io::Error::last_os_error());
                }
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGKILL) != 0 {
                    return Err(io::Error::last_os_error());
                }
                // The parent may have died between fork and prctl: then nobody would kill us.
                if libc::getppid() != parent {
                    libc::_exit(1);
                }
                Ok(())
            });
        }
        let child = cmd.spawn()?;
        let pid = child.id().unwrap_or(0);
        Ok(Self { child, pid })
    }

    pub fn pid(&self) -> u32 {
        self.pid
    }

    /// Resolves when the child exits (use in `select!` to notice a dead plant).
    pub async fn wait(&mut self) -> io::Result<ExitStatus> {
        self.child.wait().await
    }

    /// `Some(status)` if the child has exited.
    pub fn try_wait(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// Ask the plant to stop (SIGTERM), give it `grace` to exit, then SIGKILL. Reaps it.
    pub async fn shutdown(&mut self, grace: Duration) -> io::Result<ExitStatus> {
        if let Some(status) = self.try_wait() {
            return Ok(status);
        }
        if self.pid != 0 {
            // SAFETY: plain syscall on our own child's pid, which is not reaped yet.
            unsafe {
                libc::kill(self.pid as libc::pid_t, libc::SIGTERM);
            }
        }
        match tokio::time::timeout(grace, self.child.wait()).await {
            Ok(status) => status,
            Err(_) => {
                self.child.start_kill()?;
                self.child.wait().await
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[tokio::test(flavor = "current_thread")]
    async fn child_is_started_and_stopped() {
        let mut c = PlantChild::spawn(&PathBuf::from("sleep"), &["30".into()]).unwrap();
        assert!(c.pid() > 0);
        assert!(c.try_wait().is_none());
        let t = std::time::Instant::now();
        let status = c.shutdown(Duration::from_secs(5)).await.unwrap();
        assert!(!status.success(), "killed by SIGTERM");
        assert!(t.elapsed() < Duration::from_secs(5));
    }
}
