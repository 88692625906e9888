//! Where the UAVs fly: `[Global] hosts` spreads them over hosts in even blocks of slots,
//! `N\host` places one. A host is a relay's name (`uavsim host --name NAME`); `world` is the
//! world's own host. Placement changes no result: `mission.json` leaves it out.

use super::context::{At, Ctx};
use super::keys::Keys;
use crate::MissionError;

use model::hosts::{WORLD_HOST, is_host_name};

const HOST_NAME: &str =
    "a host name: 1 to 32 letters, digits, '-' or '_' (`world` is the world's own host)";

/// One host name, checked.
pub fn host_name(ctx: &Ctx, at: At, value: &str) -> Result<String, MissionError> {
    let name = value.trim();
    if is_host_name(name) {
        Ok(name.to_string())
    } else {
        Err(ctx.invalid(at, HOST_NAME, value))
    }
}

/// `[Global] hosts`: a comma-separated list of distinct host names, or `None`.
pub fn host_list(ctx: &Ctx, global: &Keys) -> Result<Option<Vec<String>>, MissionError> {
    global.read("hosts", None, |at, v| {
        let mut names: Vec<String> = Vec::new();
        for part in v.split(',') {
            let name = host_name(ctx, at, part)?;
            if names.contains(&name) {
                return Err(ctx.invalid(at, "a list of distinct host names", v));
            }
            names.push(name);
        }
        Ok(Some(names))
    })
}

/// The host of each of `count` UAVs by slot (`None`: the world's): `N\host` where written,
/// else its block of `hosts` (slots split in order into as many even blocks as hosts).
pub fn placement(list: Option<&[String]>, own: &[Option<String>]) -> Vec<Option<String>> {
    let count = own.len();
    (0..count)
        .map(|slot| {
            let name = own[slot].clone().or_else(|| {
                list.filter(|l| !l.is_empty())
                    .map(|l| l[slot * l.len() / count.max(1)].clone())
            });
            name.filter(|n| n != WORLD_HOST)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(list: &[&str]) -> Vec<String> {
        list.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn hosts_take_even_blocks_of_slots_in_order() {
        let list = names(&["world", "b"]);
        let placed = placement(Some(&list), &vec![None; 5]);
        let expected: Vec<Option<String>> =
            vec![None, None, None, Some("b".into()), Some("b".into())];
        assert_eq!(placed, expected);
        let three = names(&["a", "b", "c"]);
        let placed = placement(Some(&three), &vec![None; 6]);
        let got: Vec<&str> = placed.iter().map(|p| p.as_deref().unwrap()).collect();
        assert_eq!(got, ["a", "a", "b", "b", "c", "c"]);
    }

    #[test]
    fn an_agents_own_host_wins_and_world_means_none() {
        let list = names(&["b"]);
        let own = vec![Some("world".to_string()), None, Some("c".to_string())];
        assert_eq!(
            placement(Some(&list), &own),
            vec![None, Some("b".to_string()), Some("c".to_string())]
        );
        assert_eq!(placement(None, &[None, None]), vec![None, None]);
    }
}
