# Sourced by the cluster scripts (docs/CLUSTER.md): the `hil` command of a campaign name, so that
# every script runs the `hil campaign` presets and the capability Level 3 rose the same way.
#
#   campaign_command NAME   sets the array `campaign` to the command without --out and the
#                           sharding options: `hil campaign --preset NAME`, or for NAME
#                           `capability`, `hil capability --level3`.
campaign_command() {
    local hil=${HIL:-hil}
    case $1 in
        capability) campaign=("$hil" capability --level3) ;;
        *) campaign=("$hil" campaign --preset "$1") ;;
    esac
}
