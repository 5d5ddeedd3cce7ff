//! Transparent huge pages for the driver's memory, where a command allocates much of it.
//!
//! llvmpipe's textures and targets are the driver's `malloc`s, and a shadowed picture's maps are
//! large (five faces of 2048² for `assets/spheres.gltf`'s three lights: 80 MiB). Touching them
//! the first time, 4 KiB page by page, cost a third of such a render's CPU time in page faults
//! (with eight faces, before a cube's unreached faces went undrawn); it still saves about 100 ms.
//! glibc gives its large, mapped chunks 2 MiB pages (`madvise`) when its tunable
//! `glibc.malloc.hugetlb=1` asks, but it reads its tunables only as a process starts; so a
//! command that draws shadow maps starts itself again, once, with the tunable added.
//!
//! A user's own `GLIBC_TUNABLES` is kept, and one that names `glibc.malloc.hugetlb` (`=0`
//! turns this off) is left as it is. The process started again has
//! `HALFWAY_STARTED_WITH_HUGE_PAGES=1` in its environment and never starts again; its children
//! (a shadowed command's own) inherit both. Where the kernel gives huge pages only to memory that
//! asks (`madvise`, as here) or to all, this takes 0.52 s to 0.40 s (`docs/performance.md`);
//! where it gives none, nothing changes.

use std::ffi::{OsStr, OsString};

/// The tunable that asks glibc's `malloc` for transparent huge pages.
const HUGE_PAGES: &str = "glibc.malloc.hugetlb=1";

/// `GLIBC_TUNABLES` with huge pages asked for, from its value now; `None` where it already
/// says (either way).
pub fn tunables_with_huge_pages(now: Option<&OsStr>) -> Option<OsString> {
    match now {
        None => Some(HUGE_PAGES.into()),
        Some(now) if now.to_string_lossy().contains("glibc.malloc.hugetlb") => None,
        Some(now) if now.is_empty() => Some(HUGE_PAGES.into()),
        Some(now) => {
            let mut value = now.to_os_string();
            value.push(":");
            value.push(HUGE_PAGES);
            Some(value)
        }
    }
}

/// Starts this process again with huge pages asked for, where they are not yet; returns only
/// where it did not (already asked, or the new start failed: the command then runs as it is).
///
/// # Safety
/// No other thread may exist (as for `std::env::set_var`): the first thing in `main`.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub unsafe fn ask_for_huge_pages() {
    use std::os::unix::process::CommandExt;
    // Once at most: glibc erases tunables from a privileged (setuid) process's environment, so
    // the tunable alone would not stop a second start.
    if std::env::var_os(STARTED_AGAIN).is_some() {
        return;
    }
    let Some(tunables) = tunables_with_huge_pages(std::env::var_os("GLIBC_TUNABLES").as_deref()) else { return };
    let Ok(exe) = std::env::current_exe() else { return };
    let mut args = std::env::args_os();
    let Some(arg0) = args.next() else { return };
    // Only where this executable is the one the command named (not, say, the dynamic loader
    // running it, which would take the first argument for the program).
    if std::path::Path::new(&arg0).file_name() != exe.file_name() {
        return;
    }
    // exec only returns on failure, and then this process goes on as it would have.
    let _ = std::process::Command::new(exe)
        .arg0(arg0)
        .args(args)
        .env("GLIBC_TUNABLES", tunables)
        .env(STARTED_AGAIN, "1")
        .exec();
}

/// Set in the environment of the process started again, which then does not start again.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const STARTED_AGAIN: &str = "HALFWAY_STARTED_WITH_HUGE_PAGES";

/// Elsewhere there is no such tunable.
#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub unsafe fn ask_for_huge_pages() {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn huge_pages_are_added_to_a_users_tunables_and_never_twice() {
        assert_eq!(tunables_with_huge_pages(None).unwrap(), "glibc.malloc.hugetlb=1");
        assert_eq!(tunables_with_huge_pages(Some("".as_ref())).unwrap(), "glibc.malloc.hugetlb=1");
        assert_eq!(
            tunables_with_huge_pages(Some("glibc.malloc.arena_max=2".as_ref())).unwrap(),
            "glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1"
        );
        // Asked for already, or turned off by the user: left alone (and so no second start).
        assert_eq!(tunables_with_huge_pages(Some("glibc.malloc.hugetlb=1".as_ref())), None);
        assert_eq!(tunables_with_huge_pages(Some("a=1:glibc.malloc.hugetlb=0".as_ref())), None);
    }
}
